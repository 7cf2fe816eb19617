#include "pipeline/skeleton/kinematic_tree.h"

#include <gtest/gtest.h>

#include "pipeline/skeleton/standard_trees.h"
#include "tests/testing/status_matchers.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::IsOk;
using ::posetransfer::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr int kNone = KinematicTree::kNone;

void ExpectConsistent(const KinematicTree& tree) {
  int in_levels = 0;
  for (size_t d = 0; d < tree.levels().size(); ++d) {
    for (int j : tree.levels()[d]) {
      ++in_levels;
      if (d == 0) {
        EXPECT_EQ(j, 0);
      } else {
        const int p = tree.parents()[j];
        // The parent sits exactly one level up.
        EXPECT_NE(std::find(tree.levels()[d - 1].begin(), tree.levels()[d - 1].end(), p),
                  tree.levels()[d - 1].end());
      }
    }
  }
  EXPECT_EQ(in_levels, tree.num_joints());
  for (int j = 0; j < tree.num_joints(); ++j) {
    EXPECT_EQ(tree.is_leaf(j), tree.children()[j].empty()) << tree.joint_names()[j];
    if (!tree.is_leaf(j)) EXPECT_EQ(tree.parents()[tree.primary_child()[j]], j);
    EXPECT_EQ(*tree.JointIndex(tree.joint_names()[j]), j);
  }
}

TEST(KinematicTree, Humanoid24FollowsSmplOrder) {
  const KinematicTree& tree = Humanoid24Tree();
  ASSERT_EQ(tree.num_joints(), 24);
  EXPECT_EQ(tree.name(), "humanoid-24");
  EXPECT_EQ(tree.joint_names()[0], "pelvis");
  EXPECT_EQ(tree.joint_names()[15], "head");
  EXPECT_EQ(tree.joint_names()[23], "right_hand");
  EXPECT_THAT(tree.children()[0], ElementsAre(1, 2, 3));
  EXPECT_THAT(tree.children()[9], ElementsAre(12, 13, 14));
  EXPECT_EQ(tree.primary_child()[9], 12);
  EXPECT_TRUE(tree.is_leaf(10) && tree.is_leaf(11) && tree.is_leaf(15) && tree.is_leaf(22) &&
              tree.is_leaf(23));
  EXPECT_EQ(tree.levels().size(), 9u);  // pelvis ... hands
  ExpectConsistent(tree);
}

TEST(KinematicTree, Quadruped26HasFourLegsAndATail) {
  const KinematicTree& tree = Quadruped26Tree();
  ASSERT_EQ(tree.num_joints(), 26);
  EXPECT_THAT(tree.children()[0], ElementsAre(1, 7, 18, 22));
  EXPECT_THAT(tree.children()[3], ElementsAre(4, 10, 14));
  int leaves = 0;
  for (int j = 0; j < tree.num_joints(); ++j) leaves += tree.is_leaf(j);
  EXPECT_EQ(leaves, 6);  // muzzle, tail tip, four paws
  ExpectConsistent(tree);
}

TEST(KinematicTree, StandardTreeByName) {
  EXPECT_EQ(*StandardTree("humanoid-24"), &Humanoid24Tree());
  EXPECT_EQ(*StandardTree("quadruped-26"), &Quadruped26Tree());
  EXPECT_THAT(StandardTree("smpl"), StatusIs(absl::StatusCode::kNotFound));
}

TEST(KinematicTree, CreateRefusesMalformedTables) {
  EXPECT_THAT(KinematicTree::Create("t", {"a", "b"}, {kNone, 0}, {1, kNone}), IsOk());
  EXPECT_THAT(KinematicTree::Create("t", {"a", "b"}, {kNone, 1}, {1, kNone}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("before")));
  EXPECT_THAT(KinematicTree::Create("t", {"a", "a"}, {kNone, 0}, {1, kNone}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("repeated")));
  EXPECT_THAT(KinematicTree::Create("t", {"a", "b"}, {kNone, 0}, {kNone, kNone}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("primary child")));
  EXPECT_THAT(KinematicTree::Create("t", {"a", "b", "c"}, {kNone, 0, 0}, {1, 2, kNone}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("primary child")));
  EXPECT_THAT(KinematicTree::Create("t", {"a"}, {kNone, 0}, {kNone}),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::pipeline
