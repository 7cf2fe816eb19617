// Random mutations of valid bitstreams: the decoder must answer every one with a status,
// never a crash (run under ASan + UBSan by scripts/test.sh --sanitize).
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "pipeline/codec/draco_codec.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

std::string Mutate(const std::string& valid, std::mt19937& rng) {
  std::string bytes = valid;
  std::uniform_int_distribution<int> kind(0, 5);
  auto position = [&](size_t size) {
    return std::uniform_int_distribution<size_t>(0, size - 1)(rng);
  };
  switch (kind(rng)) {
    case 0: {  // flip 1-8 bits
      const int flips = std::uniform_int_distribution<int>(1, 8)(rng);
      for (int i = 0; i < flips; ++i) bytes[position(bytes.size())] ^= char(1 << (rng() % 8));
      break;
    }
    case 1:  // overwrite a byte anywhere, often in the header
      bytes[rng() % 2 ? position(std::min<size_t>(bytes.size(), 32)) : position(bytes.size())] =
          static_cast<char>(rng());
      break;
    case 2:  // truncate
      bytes.resize(position(bytes.size()));
      break;
    case 3:  // insert junk
      bytes.insert(position(bytes.size()), std::string(1 + rng() % 16, static_cast<char>(rng())));
      break;
    case 4:  // erase a run
      bytes.erase(position(bytes.size()), 1 + rng() % 16);
      break;
    default:  // keep the magic, randomise the rest
      for (size_t i = 5; i < bytes.size(); ++i) {
        if (rng() % 4 == 0) bytes[i] = static_cast<char>(rng());
      }
  }
  return bytes;
}

TEST(DracoDecode, TenThousandMutationsNeverCrash) {
  const Mesh mesh = testing::Icosphere(2);
  VertexAttribute weights{"w", AttributeValues::Constant(mesh.num_vertices(), 3, 1.0f / 3)};
  std::vector<std::string> seeds;
  for (DracoMethod method : {DracoMethod::kSequential, DracoMethod::kEdgebreaker}) {
    for (int bits : {0, 11}) {
      auto bytes = EncodeDraco(mesh, {weights}, {.method = method, .position_bits = bits});
      ASSERT_TRUE(bytes.ok()) << bytes.status();
      seeds.push_back(*bytes);
    }
  }
  std::mt19937 rng(20261213);
  int accepted = 0;
  constexpr int kMutations = 10'000;
  for (int i = 0; i < kMutations; ++i) {
    const std::string bytes = Mutate(seeds[i % seeds.size()], rng);
    const auto decoded = DecodeDraco(bytes, {.limits = {.max_vertices = 5000}});
    if (decoded.ok()) {
      ++accepted;
      EXPECT_TRUE(decoded->mesh.Validate().ok());
    } else {
      EXPECT_TRUE(decoded.status().code() == absl::StatusCode::kInvalidArgument ||
                  decoded.status().code() == absl::StatusCode::kResourceExhausted)
          << decoded.status();
    }
  }
  // Most mutations must be caught; a few (bits flipped inside coordinates) decode.
  EXPECT_LT(accepted, kMutations / 2);
}

TEST(DracoDecode, RandomBytesAreRefused) {
  std::mt19937 rng(3);
  for (int i = 0; i < 2000; ++i) {
    std::string bytes(1 + rng() % 512, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    if (i % 2 == 0) bytes.replace(0, std::min<size_t>(5, bytes.size()), "DRACO");
    EXPECT_EQ(DecodeDraco(bytes).status().code(), absl::StatusCode::kInvalidArgument);
  }
}

}  // namespace
}  // namespace posetransfer::pipeline
