#include "client/bvh_writer.h"

#include <functional>
#include <map>
#include <random>
#include <sstream>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"

namespace posetransfer::client {
namespace {

using ::testing::HasSubstr;

Eigen::Matrix3d Zxy(const Eigen::Vector3d& degrees) {
  const Eigen::Vector3d r = degrees * M_PI / 180;
  return (Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

TEST(ZxyEulerDegrees, InvertsZxyComposition) {
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d R = RandomRotation(rng);
    EXPECT_TRUE(Zxy(ZxyEulerDegrees(R)).isApprox(R, 1e-9)) << R;
  }
  // Gimbal lock: x = +-90 degrees.
  const Eigen::Matrix3d locked = Zxy({30, 90, 0});
  EXPECT_TRUE(Zxy(ZxyEulerDegrees(locked)).isApprox(locked, 1e-9));
}

// A BVH reader just big enough to run forward kinematics over what FormatBvh wrote.
struct ParsedBvh {
  std::vector<std::string> names;
  std::vector<int> parents;
  std::vector<Eigen::Vector3d> offsets;
  std::vector<std::vector<double>> frames;

  explicit ParsedBvh(const std::string& text) {
    std::istringstream in(text);
    std::string token;
    std::vector<int> stack;
    bool end_site = false;
    while (in >> token && token != "MOTION") {
      if (token == "ROOT" || token == "JOINT") {
        std::string name;
        in >> name;
        parents.push_back(stack.empty() ? -1 : stack.back());
        names.push_back(name);
        offsets.emplace_back();
      } else if (token == "End") {
        in >> token;  // Site
        end_site = true;
      } else if (token == "{") {
        if (!end_site) stack.push_back(static_cast<int>(names.size()) - 1);
      } else if (token == "}") {
        if (end_site) end_site = false;
        else stack.pop_back();
      } else if (token == "OFFSET") {
        Eigen::Vector3d o;
        in >> o.x() >> o.y() >> o.z();
        if (!end_site) offsets.back() = o;
      }
    }
    int count = 0;
    double frame_time = 0;
    in >> token >> count >> token >> token >> frame_time;  // Frames: N Frame Time: t
    for (int f = 0; f < count; ++f) {
      std::vector<double> values(3 + 3 * names.size());
      for (double& v : values) in >> v;
      frames.push_back(values);
    }
  }

  // Joint positions of frame f, keyed by name.
  std::map<std::string, Eigen::Vector3d> Positions(int f) const {
    std::map<std::string, Eigen::Vector3d> out;
    std::vector<Eigen::Matrix3d> global(names.size());
    std::vector<Eigen::Vector3d> position(names.size());
    for (size_t j = 0; j < names.size(); ++j) {  // file order: parents first
      const Eigen::Matrix3d local = Zxy({frames[f][3 + 3 * j], frames[f][4 + 3 * j], frames[f][5 + 3 * j]});
      if (parents[j] < 0) {
        position[j] = Eigen::Vector3d(frames[f][0], frames[f][1], frames[f][2]) + offsets[j];
        global[j] = local;
      } else {
        position[j] = position[parents[j]] + global[parents[j]] * offsets[j];
        global[j] = global[parents[j]] * local;
      }
      out[names[j]] = position[j];
    }
    return out;
  }
};

TEST(FormatBvh, ForwardKinematicsOfTheFileReproducesThePose) {
  // A small tree whose joints are not in depth-first order.
  BvhSkeleton skeleton;
  skeleton.joint_names = {"hips", "left leg", "spine", "left_foot", "head", "arm"};
  skeleton.parents = {-1, 0, 0, 1, 2, 2};
  skeleton.rest.resize(6, 3);
  skeleton.rest << 0, 1, 0, 0.1, 0.5, 0, 0, 1.4, 0, 0.1, 0.05, 0.1, 0, 1.7, 0, 0.4, 1.5, 0;
  std::mt19937 rng(5);
  std::vector<BvhFrame> frames(3);
  for (BvhFrame& frame : frames) {
    frame.root_position = Eigen::Vector3d::Random();
    for (int j = 0; j < 6; ++j) frame.local.push_back(RandomRotation(rng));
  }
  PT_ASSERT_OK_AND_ASSIGN(const std::string text, FormatBvh(skeleton, frames, 1.0 / 24));
  EXPECT_THAT(text, HasSubstr("Frame Time: 0.041667"));
  const ParsedBvh parsed(text);
  ASSERT_EQ(parsed.names.size(), 6u);
  ASSERT_EQ(parsed.frames.size(), 3u);
  for (int f = 0; f < 3; ++f) {
    // The expected pose: p_j = p_parent + G_parent (rest_j - rest_parent), G_j = G_parent L_j.
    std::vector<Eigen::Matrix3d> G(6);
    std::vector<Eigen::Vector3d> p(6);
    for (int j = 0; j < 6; ++j) {
      const int parent = skeleton.parents[j];
      if (parent < 0) {
        p[j] = frames[f].root_position;
        G[j] = frames[f].local[j];
      } else {
        p[j] = p[parent] + G[parent] * (skeleton.rest.row(j) - skeleton.rest.row(parent)).transpose();
        G[j] = G[parent] * frames[f].local[j];
      }
    }
    const std::map<std::string, Eigen::Vector3d> got = parsed.Positions(f);
    for (int j = 0; j < 6; ++j) {
      std::string name = skeleton.joint_names[j];
      std::replace(name.begin(), name.end(), ' ', '_');
      ASSERT_TRUE(got.count(name)) << name;
      EXPECT_LT((got.at(name) - p[j]).norm(), 1e-5) << "frame " << f << " joint " << name;
    }
  }
}

TEST(FormatBvh, RefusesBrokenSkeletons) {
  BvhSkeleton two_roots{{"a", "b"}, {-1, -1}, Eigen::Matrix<double, -1, 3, Eigen::RowMajor>::Zero(2, 3)};
  EXPECT_THAT(FormatBvh(two_roots, {}, 0.1), testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("root")));
  BvhSkeleton bad_parent{{"a", "b"}, {-1, 7}, Eigen::Matrix<double, -1, 3, Eigen::RowMajor>::Zero(2, 3)};
  EXPECT_THAT(FormatBvh(bad_parent, {}, 0.1), testing::StatusIs(absl::StatusCode::kInvalidArgument));
  BvhSkeleton ok{{"a", "b"}, {-1, 0}, Eigen::Matrix<double, -1, 3, Eigen::RowMajor>::Zero(2, 3)};
  BvhFrame short_frame{Eigen::Vector3d::Zero(), {Eigen::Matrix3d::Identity()}};
  EXPECT_THAT(FormatBvh(ok, {short_frame}, 0.1),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("1 rotations for 2")));
}

}  // namespace
}  // namespace posetransfer::client
