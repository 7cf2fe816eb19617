// Every test starts from the same LibTorch generator state, whatever ran before it in the
// process and whatever filter chose it. LibTorch seeds its default generator at random in
// each process, so an unseeded network would differ from run to run, and a test whose
// outcome hangs on a near tie (an untrained network's facing, say) would pass or fail by
// chance. Linked into model_test, whose tests build networks; a test that needs another
// seed sets its own.
#include <cstdint>

#include <ATen/Context.h>
#include <gtest/gtest.h>

namespace posetransfer::testing {
namespace {

constexpr uint64_t kTestSeed = 1;

class SeedTorchAtEachTest : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo& /*test*/) override { at::manual_seed(kTestSeed); }
};

const bool kRegistered = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new SeedTorchAtEachTest);
  return true;
}();

}  // namespace
}  // namespace posetransfer::testing
