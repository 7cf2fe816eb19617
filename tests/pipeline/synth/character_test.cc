#include "pipeline/synth/character.h"

#include <algorithm>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/synth/poses.h"

namespace posetransfer::pipeline::synth {
namespace {

class CharacterTest : public ::testing::TestWithParam<int> {};

TEST_P(CharacterTest, MeshesWeightsAndProportionsAreInRange) {
  const bool humanoid = GetParam() % 2 == 0;
  const KinematicTree& tree = humanoid ? Humanoid24Tree() : Quadruped26Tree();
  const Character c = BuildCharacter(tree, "x", 1000 + GetParam());
  for (const RestMesh* r : {&c.train, &c.test}) {
    EXPECT_TRUE(r->mesh.Validate().ok());
    ASSERT_EQ(r->weights.rows(), r->mesh.num_vertices());
    ASSERT_EQ(r->weights.cols(), tree.num_joints());
    EXPECT_GE(r->weights.minCoeff(), 0.0f);
    EXPECT_LT((r->weights.rowwise().sum().array() - 1.0f).abs().maxCoeff(), 1e-5f);
  }
  EXPECT_GE(c.train.mesh.num_vertices(), 1000 * 0.98);
  EXPECT_LE(c.train.mesh.num_vertices(), 3000 * 1.02);
  EXPECT_GE(c.test.mesh.num_vertices(), 5000 * 0.98);
  EXPECT_LE(c.test.mesh.num_vertices(), 12000 * 1.02);
  EXPECT_NEAR(c.test.mesh.V.col(1).minCoeff(), 0.0f, 1e-6f);  // on the floor
  if (humanoid) {
    EXPECT_GE(c.height, 1.4);
    EXPECT_LE(c.height, 2.3);  // 2.0 m bodies, plus a hat
  }
  // Rest bones point along the shared rest directions (what makes the oracle exact).
  const Joints d = RestDirections(tree);
  for (int j = 1; j < tree.num_joints(); ++j) {
    const Eigen::RowVector3d bone = c.rest_joints.row(j) - c.rest_joints.row(tree.parents()[j]);
    EXPECT_NEAR(bone.normalized().dot(d.row(j)), 1.0, 1e-9) << j;
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, CharacterTest, ::testing::Range(0, 4));

TEST(Character, DeterministicForASeedAndVariedAcrossSeeds) {
  const Character a = BuildCharacter(Humanoid24Tree(), "a", 7);
  const Character b = BuildCharacter(Humanoid24Tree(), "a", 7);
  const Character c = BuildCharacter(Humanoid24Tree(), "c", 8);
  EXPECT_EQ(a.train.mesh.V, b.train.mesh.V);
  EXPECT_EQ(a.test.mesh.F, b.test.mesh.F);
  EXPECT_EQ(a.test.weights, b.test.weights);
  EXPECT_NE(a.test.mesh.num_vertices(), c.test.mesh.num_vertices());
}

// The game-character styles appear across seeds, and a headless body ends at the neck.
TEST(Character, StylesVaryAcrossSeedsAndHeadlessBodiesEndAtTheNeck) {
  std::set<std::string> seen;
  int headless = 0;
  for (uint64_t seed = 0; seed < 40 && (headless == 0 || seen.size() < 4); ++seed) {
    const Character c = BuildCharacter(Humanoid24Tree(), "s", seed);
    const auto has = [&](const char* trait) {
      return std::find(c.traits.begin(), c.traits.end(), trait) != c.traits.end();
    };
    for (const char* style : {"bulky", "armour", "big_head", "headless"}) {
      if (has(style)) seen.insert(style);
    }
    if (has("hat")) continue;
    const double neck = c.rest_joints(15, 1), top = c.test.mesh.V.col(1).maxCoeff();
    if (has("headless")) {
      ++headless;
      EXPECT_LT(top, neck + 0.08) << seed;
    } else {
      EXPECT_GT(top, neck + 0.12) << seed;
    }
  }
  EXPECT_EQ(seen.size(), 4u);
  EXPECT_GT(headless, 0);
}

}  // namespace
}  // namespace posetransfer::pipeline::synth
