#include "pipeline/codec/gltf_scene.h"

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/file_io.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/gltf_scene_test_" + name;
}

std::string Base64(const std::vector<unsigned char>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = (bytes[i] << 16) | (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0) |
                       (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

// A glTF JSON document with one embedded buffer; Add() appends one accessor.
struct DocumentBuilder {
  Json doc = {{"asset", {{"version", "2.0"}}}};
  std::vector<unsigned char> buffer;

  template <typename T>
  int Add(const std::vector<T>& values, int component_type, const std::string& type, size_t count) {
    while (buffer.size() % 4) buffer.push_back(0);
    const size_t offset = buffer.size();
    const auto* p = reinterpret_cast<const unsigned char*>(values.data());
    buffer.insert(buffer.end(), p, p + values.size() * sizeof(T));
    doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", values.size() * sizeof(T)}});
    Json accessor = {{"bufferView", doc["bufferViews"].size() - 1}, {"componentType", component_type},
                     {"type", type}, {"count", count}};
    doc["accessors"].push_back(accessor);
    return static_cast<int>(doc["accessors"].size()) - 1;
  }

  std::string Finish() {
    doc["buffers"] = Json::array({{{"byteLength", buffer.size()},
                                   {"uri", "data:application/octet-stream;base64," + Base64(buffer)}}});
    return doc.dump();
  }
};

constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123;

// A tetrahedron skinned to two joints: A at the origin, B one unit up (rotated 90 degrees
// about Z in the scene, identity at animation time 0 -> 90 degrees at time 1). The mesh
// node's translation must be ignored (glTF skins).
struct SkinnedTetrahedron {
  std::vector<float> positions = {0, 0, 0.5f, 1, 2, 0, -1, 1.5f, 0, 0.3f, 1.2f, -0.7f};
  std::vector<float> weights = {1, 0, 0, 0, 0, 1, 0, 0, 0.5f, 0.5f, 0, 0, 0.25f, 0.75f, 0, 0};
  Eigen::Quaterniond b_rotation{Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())};

  std::string Json() const {
    DocumentBuilder b;
    const int pos = b.Add(positions, kFloat, "VEC3", 4);
    const int idx = b.Add(std::vector<uint16_t>{0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2}, kUnsignedShort, "SCALAR", 12);
    const int joints = b.Add(std::vector<uint8_t>{0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0}, kUnsignedByte, "VEC4", 4);
    const int w = b.Add(weights, kFloat, "VEC4", 4);
    std::vector<float> ibm(32, 0.f);
    for (int d = 0; d < 4; ++d) ibm[5 * d] = ibm[16 + 5 * d] = 1;
    ibm[16 + 13] = -1;  // B: translate(0, -1, 0), column-major
    const int ibms = b.Add(ibm, kFloat, "MAT4", 2);
    const int times = b.Add(std::vector<float>{0, 1}, kFloat, "SCALAR", 2);
    const Eigen::Quaternionf q = b_rotation.cast<float>();
    const int rotations = b.Add(std::vector<float>{0, 0, 0, 1, q.x(), q.y(), q.z(), q.w()}, kFloat, "VEC4", 2);
    b.doc["meshes"] = Json::array({{{"primitives", Json::array({{{"attributes",
        {{"POSITION", pos}, {"JOINTS_0", joints}, {"WEIGHTS_0", w}}}, {"indices", idx}}})}}});
    b.doc["skins"] = Json::array({{{"joints", {1, 2}}, {"inverseBindMatrices", ibms}}});
    b.doc["nodes"] = Json::array(
        {{{"mesh", 0}, {"skin", 0}, {"translation", {100, 0, 0}}},
         {{"children", {2}}},
         {{"translation", {0, 1, 0}}, {"rotation", {q.x(), q.y(), q.z(), q.w()}}}});
    b.doc["scenes"] = Json::array({{{"nodes", {0, 1}}}});
    b.doc["scene"] = 0;
    b.doc["animations"] = Json::array({{{"samplers", Json::array({{{"input", times}, {"output", rotations}}})},
                                        {"channels", Json::array({{{"sampler", 0},
                                          {"target", {{"node", 2}, {"path", "rotation"}}}}})}}});
    return b.Finish();
  }

  // Where vertex v lands with joint B rotated by `rotation`.
  Eigen::Vector3d Expected(int v, const Eigen::Quaterniond& rotation) const {
    const Eigen::Vector3d p(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
    const Eigen::Vector3d up(0, 1, 0);
    const Eigen::Vector3d b = up + rotation * (p - up);
    return weights[4 * v] * p + weights[4 * v + 1] * b;
  }
};

TEST(GltfScene, PlainMeshRoundTripsThroughGlbAndGltf) {
  const Mesh sphere = testing::Icosphere(2);
  for (const std::string name : {"plain.glb", "plain.gltf"}) {
    ASSERT_THAT(WriteGltf(TempPath(name), sphere), testing::IsOk());
    PT_ASSERT_OK_AND_ASSIGN(const GltfScene scene, GltfScene::Read(TempPath(name)));
    EXPECT_FALSE(scene.has_skin());
    EXPECT_EQ(scene.mesh().V, sphere.V) << name;
    EXPECT_EQ(scene.mesh().F, sphere.F) << name;
    PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh via_file, ReadMeshFile(TempPath(name)));
    EXPECT_EQ(via_file.mesh.V, sphere.V);
  }
}

TEST(GltfScene, MeshFileReadsAndWritesGlb) {
  const Mesh sphere = testing::Icosphere(1);
  ASSERT_THAT(WriteMeshFile(TempPath("file.glb"), AttributedMesh{sphere, {}}), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const std::string bytes, ReadFileBytes(TempPath("file.glb"), 1 << 20));
  EXPECT_EQ(bytes.substr(0, 4), "glTF");
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh decoded, DecodeMeshBytes(bytes));
  EXPECT_EQ(decoded.mesh.V, sphere.V);
  EXPECT_EQ(decoded.mesh.F, sphere.F);
}

TEST(GltfScene, RigIsASkinBoundInTheMeshPoseAndTurnedUpright) {
  const Mesh sphere = testing::Icosphere(1);
  GltfRig rig;
  rig.joint_names = {"root", "child", "leaf"};
  rig.parents = {-1, 0, 1};
  rig.joints.resize(3, 3);
  rig.joints << 0, 0, 0, 0, 0, 0.5f, 0, 0, 1;
  rig.weights = Eigen::MatrixXf::Zero(sphere.num_vertices(), 3);
  for (int64_t v = 0; v < sphere.num_vertices(); ++v) {
    const float t = std::clamp(sphere.V(v, 2) * 0.5f + 0.5f, 0.f, 1.f);
    rig.weights(v, 0) = 1 - t;
    rig.weights(v, 1) = t;
  }
  // +Z up -> +Y up.
  const Eigen::Matrix3f to_y = Eigen::AngleAxisf(-M_PI / 2, Eigen::Vector3f::UnitX()).toRotationMatrix();
  ASSERT_THAT(WriteGltf(TempPath("rig.glb"), sphere, &rig, to_y), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const GltfScene scene, GltfScene::Read(TempPath("rig.glb")));
  EXPECT_TRUE(scene.has_skin());
  const Vertices upright = sphere.V * to_y.transpose();
  EXPECT_TRUE(scene.mesh().V.isApprox(upright, 1e-5f));
  // Read back as a rig: the same joints, upright as the mesh, and the same weights.
  PT_ASSERT_OK_AND_ASSIGN(const GltfRig skin, scene.Skin());
  EXPECT_EQ(skin.joint_names, rig.joint_names);
  EXPECT_EQ(skin.parents, rig.parents);
  EXPECT_TRUE(skin.joints.isApprox(rig.joints * to_y.transpose(), 1e-5f)) << skin.joints;
  EXPECT_LT((skin.weights - rig.weights).cwiseAbs().maxCoeff(), 1e-5f);

  GltfRig bad = rig;
  bad.parents = {1, 0, 1};  // a cycle
  EXPECT_THAT(WriteGltf(TempPath("bad.glb"), sphere, &bad),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("tree")));
  bad = rig;
  bad.weights.conservativeResize(10, 3);
  EXPECT_THAT(WriteGltf(TempPath("bad.glb"), sphere, &bad),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("does not match")));
}

TEST(GltfScene, SkinnedMeshIsReadAsAViewerShowsIt) {
  const SkinnedTetrahedron tet;
  PT_ASSERT_OK_AND_ASSIGN(const GltfScene scene, GltfScene::Parse(tet.Json(), ""));
  ASSERT_EQ(scene.mesh().num_vertices(), 4);
  EXPECT_TRUE(scene.has_skin());
  for (int v = 0; v < 4; ++v) {
    EXPECT_TRUE(scene.mesh().V.row(v).cast<double>().transpose().isApprox(tet.Expected(v, tet.b_rotation), 1e-5))
        << "vertex " << v << ": " << scene.mesh().V.row(v);
  }
}

// A skin's joints are its nodes at their world places (the skinned mesh node's own
// transform is no part of them), unnamed nodes named by index; a mesh without a skin holds
// no rig.
TEST(GltfScene, SkinIsTheRigOfTheMeshAsShown) {
  const SkinnedTetrahedron tet;
  PT_ASSERT_OK_AND_ASSIGN(const GltfScene scene, GltfScene::Parse(tet.Json(), ""));
  PT_ASSERT_OK_AND_ASSIGN(const GltfRig skin, scene.Skin());
  EXPECT_EQ(skin.joint_names, (std::vector<std::string>{"node 1", "node 2"}));
  EXPECT_EQ(skin.parents, (std::vector<int>{-1, 0}));
  ASSERT_EQ(skin.joints.rows(), 2);
  EXPECT_TRUE(skin.joints.row(0).isZero(1e-6f)) << skin.joints;
  EXPECT_TRUE(skin.joints.row(1).isApprox(Eigen::RowVector3f(0, 1, 0), 1e-6f)) << skin.joints;
  ASSERT_EQ(skin.weights.rows(), 4);
  for (int v = 0; v < 4; ++v) {
    EXPECT_FLOAT_EQ(skin.weights(v, 0), tet.weights[4 * v]) << v;
    EXPECT_FLOAT_EQ(skin.weights(v, 1), tet.weights[4 * v + 1]) << v;
  }
  ASSERT_THAT(WriteGltf(TempPath("no_skin.glb"), testing::Icosphere(1)), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const GltfScene plain, GltfScene::Read(TempPath("no_skin.glb")));
  EXPECT_THAT(plain.Skin(), testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("skin")));
}

TEST(GltfScene, AnimationIsSampledWithSlerp) {
  const SkinnedTetrahedron tet;
  PT_ASSERT_OK_AND_ASSIGN(const GltfScene scene, GltfScene::Parse(tet.Json(), ""));
  ASSERT_EQ(scene.num_animations(), 1);
  EXPECT_DOUBLE_EQ(scene.AnimationDuration(0), 1.0);
  PT_ASSERT_OK_AND_ASSIGN(const Mesh half, scene.Posed(0, 0.5));
  const Eigen::Quaterniond q45(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()));
  for (int v = 0; v < 4; ++v) {
    EXPECT_TRUE(half.V.row(v).cast<double>().transpose().isApprox(tet.Expected(v, q45), 1e-5)) << v;
  }
  PT_ASSERT_OK_AND_ASSIGN(const Mesh start, scene.Posed(0, -3));  // clamped to t = 0
  EXPECT_TRUE(start.V.row(1).cast<double>().transpose().isApprox(tet.Expected(1, Eigen::Quaterniond::Identity()), 1e-5));
  EXPECT_THAT(scene.Posed(1, 0).status(), testing::StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(GltfScene, WrittenVerticesAreWhatTheFileShowsAndTheRigIsKept) {
  const SkinnedTetrahedron tet;
  PT_ASSERT_OK_AND_ASSIGN(const GltfScene scene, GltfScene::Parse(tet.Json(), ""));
  Vertices moved = scene.mesh().V;
  moved.col(0).array() += 0.25f;
  moved.row(3) *= 1.5f;
  ASSERT_THAT(scene.WriteWithVertices(TempPath("moved.glb"), moved), testing::IsOk());
  PT_ASSERT_OK_AND_ASSIGN(const GltfScene again, GltfScene::Read(TempPath("moved.glb")));
  EXPECT_TRUE(again.has_skin());
  EXPECT_EQ(again.num_animations(), 1);
  EXPECT_TRUE(again.mesh().V.isApprox(moved, 1e-5f)) << again.mesh().V << "\nvs\n" << moved;
  EXPECT_EQ(again.mesh().F, scene.mesh().F);
  EXPECT_THAT(scene.WriteWithVertices(TempPath("x.glb"), moved.topRows(2)),
              testing::StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(GltfScene, MalformedFilesAreRefusedWithAReason) {
  EXPECT_THAT(GltfScene::Parse("glTF\x02\0\0\0garbage", "").status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(GltfScene::Parse("{\"asset\": {\"version\": \"2.0\"}}", "").status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no triangle")));

  const auto with = [](auto&& edit) {
    Json doc = Json::parse(SkinnedTetrahedron().Json());
    edit(doc);
    return GltfScene::Parse(doc.dump(), "").status();
  };
  EXPECT_THAT(with([](Json& d) { d["accessors"][0]["count"] = 1000; }),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("runs past its buffer")));
  EXPECT_THAT(with([](Json& d) { d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 1; }),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("wrong type")));
  EXPECT_THAT(with([](Json& d) {
                d["accessors"][1]["componentType"] = kFloat;
                d["accessors"][1]["count"] = 6;
              }),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("unsigned")));
  EXPECT_THAT(with([](Json& d) { d["nodes"][1]["children"] = {1}; }),
              testing::StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(with([](Json& d) { d["extensionsRequired"] = {"KHR_draco_mesh_compression"}; }),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("Draco")));
  EXPECT_THAT(with([](Json& d) { d["buffers"][0]["uri"] = "/etc/passwd"; }),
              testing::StatusIs(absl::StatusCode::kInvalidArgument));
  const absl::Status big = GltfScene::Parse(SkinnedTetrahedron().Json(), "", {.max_vertices = 3}).status();
  EXPECT_THAT(big, testing::StatusIs(absl::StatusCode::kResourceExhausted));
}

TEST(GltfScene, OutOfRangeIndicesAreRefused) {
  DocumentBuilder b;
  const int pos = b.Add(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}, kFloat, "VEC3", 3);
  const int idx = b.Add(std::vector<uint16_t>{0, 1, 7}, kUnsignedShort, "SCALAR", 3);
  b.doc["meshes"] = Json::array({{{"primitives", Json::array({{{"attributes", {{"POSITION", pos}}}, {"indices", idx}}})}}});
  b.doc["nodes"] = Json::array({{{"mesh", 0}}});
  EXPECT_THAT(GltfScene::Parse(b.Finish(), "").status(),
              testing::StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("out of range")));
}

}  // namespace
}  // namespace posetransfer::pipeline
