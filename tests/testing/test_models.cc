#include "tests/testing/test_models.h"

#include <ATen/ATen.h>

#include "pipeline/model/model_repository.h"
#include "pipeline/skeleton/standard_trees.h"

namespace posetransfer::testing {

absl::StatusOr<int64_t> PublishTinyModel(const std::string& root, const std::string& name,
                                         uint64_t seed) {
  at::manual_seed(seed);
  pipeline::PoseTransferNet net(pipeline::Humanoid24Tree(), pipeline::PoseTransferNetOptions{8, 16, 8});
  net->eval();
  absl::StatusOr<pipeline::PublishedModel> published = pipeline::PublishModelVersion(
      root, name, net, R"({"preset":"test"})", R"({"validation_pmd":0})");
  if (!published.ok()) return published.status();
  return published->version;
}

}  // namespace posetransfer::testing
