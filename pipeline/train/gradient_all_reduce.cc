#include "pipeline/train/gradient_all_reduce.h"

#include <cstdlib>

#include <ATen/ATen.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace posetransfer::pipeline {

absl::Status DistributedOptions::Validate() const {
  if (world_size < 1) return absl::InvalidArgumentError("world_size must be >= 1");
  if (rank < 0 || rank >= world_size) {
    return absl::InvalidArgumentError(
        absl::StrCat("rank must be in [0, world_size), got ", rank, " of ", world_size));
  }
  if (master_port < 1 || master_port > 65535) {
    return absl::InvalidArgumentError("master_port must be in [1, 65535]");
  }
  if (master_addr.empty()) return absl::InvalidArgumentError("master_addr is empty");
  return absl::OkStatus();
}

void DistributedOptions::OverrideFromEnvironment() {
  auto number = [](const char* name, int& out) {
    const char* v = std::getenv(name);
    int parsed = 0;
    if (v && absl::SimpleAtoi(v, &parsed)) out = parsed;
  };
  number("WORLD_SIZE", world_size);
  number("RANK", rank);
  number("MASTER_PORT", master_port);
  if (const char* addr = std::getenv("MASTER_ADDR")) master_addr = addr;
}

struct GradientAllReduce::Group {
  int world_size = 1;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> process_group;
};

GradientAllReduce::GradientAllReduce(std::unique_ptr<Group> group) : group_(std::move(group)) {}
GradientAllReduce::~GradientAllReduce() = default;

absl::StatusOr<std::unique_ptr<GradientAllReduce>> GradientAllReduce::Create(
    const DistributedOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  try {
    c10d::TCPStoreOptions store_options;
    store_options.port = static_cast<uint16_t>(options.master_port);
    store_options.isServer = options.rank == 0;
    store_options.numWorkers = options.world_size;
    store_options.waitWorkers = true;
    store_options.timeout = std::chrono::seconds(options.timeout_seconds);
    auto store = c10::make_intrusive<c10d::TCPStore>(options.master_addr, store_options);
    auto gloo = c10d::ProcessGroupGloo::Options::create();
    gloo->timeout = std::chrono::seconds(options.timeout_seconds);
    gloo->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname(options.master_addr));
    auto group = std::make_unique<Group>();
    group->world_size = options.world_size;
    group->process_group = c10::make_intrusive<c10d::ProcessGroupGloo>(
        store, options.rank, options.world_size, gloo);
    return std::unique_ptr<GradientAllReduce>(new GradientAllReduce(std::move(group)));
  } catch (const std::exception& e) {
    return absl::UnavailableError(absl::StrCat("joining the training group at ", options.master_addr,
                                               ":", options.master_port, " failed: ", e.what()));
  }
}

absl::Status GradientAllReduce::AverageGradients(const std::vector<at::Tensor>& parameters) {
  std::vector<at::Tensor> grads;
  for (const at::Tensor& p : parameters) {
    if (p.grad().defined()) grads.push_back(p.grad());
  }
  if (grads.empty()) return absl::OkStatus();
  try {
    std::vector<at::Tensor> flat = {at::cat([&] {
      std::vector<at::Tensor> views;
      for (const at::Tensor& g : grads) views.push_back(g.reshape({-1}));
      return views;
    }())};
    group_->process_group->allreduce(flat)->wait();
    flat[0].div_(group_->world_size);
    int64_t offset = 0;
    for (const at::Tensor& g : grads) {
      g.copy_(flat[0].narrow(0, offset, g.numel()).view_as(g));
      offset += g.numel();
    }
    return absl::OkStatus();
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("gradient all-reduce failed: ", e.what()));
  }
}

absl::Status GradientAllReduce::Barrier() {
  try {
    group_->process_group->barrier()->wait();
    return absl::OkStatus();
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("barrier failed: ", e.what()));
  }
}

}  // namespace posetransfer::pipeline
