#include "pipeline/codec/gltf_scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <sstream>

#include <Eigen/Geometry>
#include <tiny_gltf.h>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/geometry/vertex_normals.h"

namespace posetransfer::pipeline {
namespace {

using Matrix4 = Eigen::Matrix4d;
constexpr int64_t kMaxGltfBytes = int64_t{1} << 30;

absl::Status Invalid(absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("glTF: ", what));
}

// --- Accessors -------------------------------------------------------------------------

double ComponentValue(const unsigned char* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const int8_t v = static_cast<int8_t>(*p);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
  return 0;
}

// Where accessor `index`'s elements live: checked against its buffer view and buffer.
struct AccessorSpan {
  const tinygltf::Accessor* accessor = nullptr;
  int components = 0;
  int component_bytes = 0;
  size_t stride = 0;
  int buffer = -1;     // -1: no buffer view, every element is zero
  size_t offset = 0;   // of element 0 in the buffer
};

absl::StatusOr<AccessorSpan> SpanOf(const tinygltf::Model& m, int index, int components,
                                    absl::string_view what) {
  if (index < 0 || index >= static_cast<int>(m.accessors.size())) {
    return Invalid(absl::StrCat(what, ": accessor ", index, " does not exist"));
  }
  AccessorSpan s;
  s.accessor = &m.accessors[index];
  const tinygltf::Accessor& a = *s.accessor;
  if (a.sparse.isSparse) return Invalid(absl::StrCat(what, ": sparse accessors are not supported"));
  s.components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
  s.component_bytes = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
  if (s.components != components || s.component_bytes <= 0) {
    return Invalid(absl::StrCat(what, ": accessor ", index, " has the wrong type"));
  }
  if (a.bufferView < 0) return s;
  if (a.bufferView >= static_cast<int>(m.bufferViews.size())) {
    return Invalid(absl::StrCat(what, ": buffer view ", a.bufferView, " does not exist"));
  }
  const tinygltf::BufferView& view = m.bufferViews[a.bufferView];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(m.buffers.size())) {
    return Invalid(absl::StrCat(what, ": buffer ", view.buffer, " does not exist"));
  }
  const size_t element = static_cast<size_t>(s.components) * s.component_bytes;
  s.stride = view.byteStride == 0 ? element : view.byteStride;
  const size_t buffer_size = m.buffers[view.buffer].data.size();
  const bool fits =
      s.stride >= element && view.byteOffset <= buffer_size &&
      view.byteLength <= buffer_size - view.byteOffset && a.byteOffset <= view.byteLength &&
      (a.count == 0 || ((a.count - 1) <= (view.byteLength - a.byteOffset) / s.stride &&
                        (a.count - 1) * s.stride + element <= view.byteLength - a.byteOffset));
  if (!fits) return Invalid(absl::StrCat(what, ": accessor ", index, " runs past its buffer"));
  s.buffer = view.buffer;
  s.offset = view.byteOffset + a.byteOffset;
  return s;
}

// Accessor `index` as count by `components` doubles, row-major; normalized integers
// become [0, 1] / [-1, 1].
absl::StatusOr<std::vector<double>> ReadAccessor(const tinygltf::Model& m, int index,
                                                 int components, absl::string_view what,
                                                 size_t max_count) {
  PT_ASSIGN_OR_RETURN(const AccessorSpan s, SpanOf(m, index, components, what));
  const tinygltf::Accessor& a = *s.accessor;
  if (a.count > max_count) {
    return absl::ResourceExhaustedError(
        absl::StrCat("glTF: ", what, ": ", a.count, " elements; at most ", max_count));
  }
  std::vector<double> out(a.count * components, 0.0);
  if (s.buffer < 0) return out;
  const unsigned char* base = m.buffers[s.buffer].data.data() + s.offset;
  for (size_t i = 0; i < a.count; ++i) {
    for (int c = 0; c < components; ++c) {
      out[i * components + c] = ComponentValue(base + i * s.stride + c * s.component_bytes,
                                               a.componentType, a.normalized);
    }
  }
  return out;
}

// --- Node transforms -------------------------------------------------------------------

struct Trs {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
  Eigen::Vector3d s = Eigen::Vector3d::Ones();
  bool has_matrix = false;
  Matrix4 matrix = Matrix4::Identity();

  Matrix4 ToMatrix() const {
    if (has_matrix) return matrix;
    Eigen::Affine3d a = Eigen::Translation3d(t) * r.normalized() * Eigen::Scaling(s);
    return a.matrix();
  }
};

Trs NodeTrs(const tinygltf::Node& node) {
  Trs trs;
  if (node.matrix.size() == 16) {
    trs.has_matrix = true;
    for (int i = 0; i < 16; ++i) trs.matrix(i % 4, i / 4) = node.matrix[i];  // column-major
    return trs;
  }
  if (node.translation.size() == 3) trs.t = {node.translation[0], node.translation[1], node.translation[2]};
  if (node.rotation.size() == 4) {
    trs.r = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    if (trs.r.norm() < 1e-12) trs.r = Eigen::Quaterniond::Identity();
  }
  if (node.scale.size() == 3) trs.s = {node.scale[0], node.scale[1], node.scale[2]};
  return trs;
}

bool IsFinite(const Matrix4& m) { return m.allFinite(); }

}  // namespace

// --- The parsed scene ------------------------------------------------------------------

struct GltfScene::Data {
  struct Instance {
    int node = -1;
    int position_accessor = -1;
    int normal_accessor = -1;
    int mesh = -1, primitive = -1;
    int skin = -1;
    int64_t first_vertex = 0;
    Vertices stored;                      // positions as the accessor holds them
    std::vector<int32_t> triangles;       // 3 per triangle, into `stored`
    std::vector<std::array<int, 4>> joints;      // per vertex: skin joint slots
    std::vector<std::array<double, 4>> weights;  // per vertex, sum 1 (or all 0)
  };
  struct Animation {
    double duration = 0;
  };

  tinygltf::Model model;
  std::vector<int> node_order;   // parents before children
  std::vector<int> node_parent;  // per node, -1 for roots
  std::vector<Instance> instances;
  std::vector<std::vector<Matrix4>> inverse_binds;  // per skin, per joint
  std::vector<double> durations;                    // per animation
  Mesh mesh;

  std::vector<Trs> RestTrs() const {
    std::vector<Trs> trs(model.nodes.size());
    for (size_t n = 0; n < trs.size(); ++n) trs[n] = NodeTrs(model.nodes[n]);
    return trs;
  }

  std::vector<Matrix4> WorldTransforms(const std::vector<Trs>& trs) const {
    std::vector<Matrix4> world(model.nodes.size(), Matrix4::Identity());
    for (int n : node_order) {
      const Matrix4 local = trs[n].ToMatrix();
      world[n] = node_parent[n] < 0 ? local : Matrix4(world[node_parent[n]] * local);
    }
    return world;
  }

  // The transform taking vertex v of `inst` from stored to world coordinates.
  Matrix4 VertexTransform(const Instance& inst, int64_t v, const std::vector<Matrix4>& world) const {
    if (inst.skin < 0) return world[inst.node];
    const std::array<double, 4>& w = inst.weights[v];
    if (w[0] + w[1] + w[2] + w[3] <= 0) return world[inst.node];
    const std::vector<int>& skin_joints = model.skins[inst.skin].joints;
    Matrix4 m = Matrix4::Zero();
    for (int k = 0; k < 4; ++k) {
      if (w[k] <= 0) continue;
      const int slot = inst.joints[v][k];
      m += w[k] * world[skin_joints[slot]] * inverse_binds[inst.skin][slot];
    }
    return m;
  }

  Mesh PosedMesh(const std::vector<Matrix4>& world) const {
    Mesh out = mesh;
    for (const Instance& inst : instances) {
      for (int64_t v = 0; v < inst.stored.rows(); ++v) {
        const Eigen::Vector4d p = VertexTransform(inst, v, world) *
                                  inst.stored.row(v).cast<double>().transpose().homogeneous();
        out.V.row(inst.first_vertex + v) = p.head<3>().cast<float>().transpose();
      }
    }
    return out;
  }

  absl::Status Build(const MeshLimits& limits);
  absl::Status AddPrimitive(int node, int mesh_index, int primitive, const MeshLimits& limits,
                            int64_t* total_vertices, int64_t* total_faces);
};

absl::Status GltfScene::Data::Build(const MeshLimits& limits) {
  for (const std::string& ext : model.extensionsRequired) {
    if (ext == "KHR_draco_mesh_compression") {
      return Invalid("Draco-compressed glTF (KHR_draco_mesh_compression) is not supported; "
                     "export the file without mesh compression");
    }
  }
  const int num_nodes = static_cast<int>(model.nodes.size());
  node_parent.assign(num_nodes, -1);
  for (int n = 0; n < num_nodes; ++n) {
    for (int c : model.nodes[n].children) {
      if (c < 0 || c >= num_nodes || node_parent[c] >= 0 || c == n) {
        return Invalid(absl::StrCat("node ", n, " has an invalid or shared child ", c));
      }
      node_parent[c] = n;
    }
  }
  // Roots of the default scene (or of every tree when the file names no scene).
  std::vector<int> roots;
  int scene = model.defaultScene;
  if (scene < 0 && !model.scenes.empty()) scene = 0;
  if (scene >= static_cast<int>(model.scenes.size())) return Invalid("the default scene does not exist");
  if (scene >= 0) {
    roots = model.scenes[scene].nodes;
  } else {
    for (int n = 0; n < num_nodes; ++n) {
      if (node_parent[n] < 0) roots.push_back(n);
    }
  }
  std::vector<bool> seen(num_nodes, false);
  std::vector<int> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) {
    if (*it < 0 || *it >= num_nodes || node_parent[*it] >= 0) {
      return Invalid(absl::StrCat("scene root ", *it, " is not a root node"));
    }
    stack.push_back(*it);
  }
  // Nodes outside the scene still get world transforms (skins may use them).
  while (!stack.empty() || node_order.size() < static_cast<size_t>(num_nodes)) {
    if (stack.empty()) {
      for (int n = 0; n < num_nodes; ++n) {
        if (!seen[n] && node_parent[n] < 0) {
          stack.push_back(n);
          break;
        }
      }
      if (stack.empty()) return Invalid("the node hierarchy has a cycle");
    }
    const int n = stack.back();
    stack.pop_back();
    if (seen[n]) return Invalid(absl::StrCat("node ", n, " appears twice in the scene"));
    seen[n] = true;
    node_order.push_back(n);
    const std::vector<int>& children = model.nodes[n].children;
    for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back(*it);
  }
  // Mesh instances of the scene, in traversal order.
  std::vector<bool> in_scene(num_nodes, scene < 0);
  for (int n : node_order) {
    if (node_parent[n] < 0) {
      in_scene[n] = in_scene[n] || std::find(roots.begin(), roots.end(), n) != roots.end();
    } else {
      in_scene[n] = in_scene[node_parent[n]];
    }
  }
  for (const tinygltf::Skin& skin : model.skins) {
    std::vector<Matrix4> ibm(skin.joints.size(), Matrix4::Identity());
    for (int j : skin.joints) {
      if (j < 0 || j >= num_nodes) return Invalid(absl::StrCat("skin joint node ", j, " does not exist"));
    }
    if (skin.inverseBindMatrices >= 0) {
      PT_ASSIGN_OR_RETURN(const std::vector<double> m,
                          ReadAccessor(model, skin.inverseBindMatrices, 16, "inverseBindMatrices",
                                       skin.joints.size()));
      if (m.size() != 16 * skin.joints.size()) return Invalid("a skin has too few inverse bind matrices");
      for (size_t j = 0; j < skin.joints.size(); ++j) {
        for (int i = 0; i < 16; ++i) ibm[j](i % 4, i / 4) = m[16 * j + i];
        if (!IsFinite(ibm[j])) return Invalid("a skin's inverse bind matrix is not finite");
      }
    }
    inverse_binds.push_back(std::move(ibm));
  }
  int64_t total_vertices = 0, total_faces = 0;
  for (int n : node_order) {
    const tinygltf::Node& node = model.nodes[n];
    if (!in_scene[n] || node.mesh < 0) continue;
    if (node.mesh >= static_cast<int>(model.meshes.size())) {
      return Invalid(absl::StrCat("node ", n, " names mesh ", node.mesh, ", which does not exist"));
    }
    if (node.skin >= static_cast<int>(model.skins.size())) {
      return Invalid(absl::StrCat("node ", n, " names skin ", node.skin, ", which does not exist"));
    }
    for (size_t p = 0; p < model.meshes[node.mesh].primitives.size(); ++p) {
      PT_RETURN_IF_ERROR(AddPrimitive(n, node.mesh, static_cast<int>(p), limits, &total_vertices,
                                      &total_faces));
    }
  }
  if (instances.empty()) return Invalid("the scene has no triangle meshes");
  mesh.V.resize(total_vertices, 3);
  mesh.F.resize(total_faces, 3);
  int64_t face = 0;
  for (const Instance& inst : instances) {
    for (size_t t = 0; t < inst.triangles.size(); t += 3, ++face) {
      for (int c = 0; c < 3; ++c) mesh.F(face, c) = static_cast<int32_t>(inst.first_vertex + inst.triangles[t + c]);
    }
  }
  mesh = PosedMesh(WorldTransforms(RestTrs()));
  return mesh.Validate(limits);
}

absl::Status GltfScene::Data::AddPrimitive(int node, int mesh_index, int primitive,
                                           const MeshLimits& limits, int64_t* total_vertices,
                                           int64_t* total_faces) {
  const tinygltf::Primitive& prim = model.meshes[mesh_index].primitives[primitive];
  if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES) return absl::OkStatus();  // lines, points, strips
  if (prim.extensions.count("KHR_draco_mesh_compression")) {
    return Invalid("Draco-compressed glTF primitives are not supported; export without mesh compression");
  }
  const auto position = prim.attributes.find("POSITION");
  if (position == prim.attributes.end()) return Invalid(absl::StrCat("mesh ", mesh_index, " has a primitive without POSITION"));
  const std::string what = absl::StrCat("mesh ", mesh_index, " primitive ", primitive);
  Instance inst;
  inst.node = node;
  inst.mesh = mesh_index;
  inst.primitive = primitive;
  inst.position_accessor = position->second;
  inst.first_vertex = *total_vertices;
  const size_t room = static_cast<size_t>(std::max<int64_t>(0, limits.max_vertices - *total_vertices));
  absl::StatusOr<std::vector<double>> p = ReadAccessor(model, position->second, 3, what + " POSITION", room);
  if (p.status().code() == absl::StatusCode::kResourceExhausted) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "glTF: the scene has more than ", limits.max_vertices, " vertices"));
  }
  PT_RETURN_IF_ERROR(p.status());
  const int64_t nv = static_cast<int64_t>(p->size() / 3);
  inst.stored.resize(nv, 3);
  for (int64_t i = 0; i < 3 * nv; ++i) inst.stored(i / 3, i % 3) = static_cast<float>((*p)[i]);
  if (const auto normal = prim.attributes.find("NORMAL"); normal != prim.attributes.end()) {
    inst.normal_accessor = normal->second;
  }
  // Triangles.
  const size_t max_indices = 3 * static_cast<size_t>(std::max<int64_t>(0, limits.max_faces - *total_faces));
  if (prim.indices >= 0) {
    const int type = prim.indices < static_cast<int>(model.accessors.size())
                         ? model.accessors[prim.indices].componentType : 0;
    if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      return Invalid(absl::StrCat(what, ": indices must be unsigned integers"));
    }
    absl::StatusOr<std::vector<double>> idx = ReadAccessor(model, prim.indices, 1, what + " indices", max_indices);
    if (idx.status().code() == absl::StatusCode::kResourceExhausted) {
      return absl::ResourceExhaustedError(absl::StrCat("glTF: the scene has more than ", limits.max_faces, " triangles"));
    }
    PT_RETURN_IF_ERROR(idx.status());
    inst.triangles.reserve(idx->size() - idx->size() % 3);
    for (size_t i = 0; i + 2 < idx->size(); i += 3) {
      for (int c = 0; c < 3; ++c) {
        const double v = (*idx)[i + c];
        if (!(v >= 0 && v < nv)) {
          return Invalid(absl::StrCat(what, ": index ", v, " is out of range [0, ", nv, ")"));
        }
        inst.triangles.push_back(static_cast<int32_t>(v));
      }
    }
  } else {
    if (static_cast<size_t>(nv) > max_indices) {
      return absl::ResourceExhaustedError(absl::StrCat("glTF: the scene has more than ", limits.max_faces, " triangles"));
    }
    for (int64_t i = 0; i + 2 < nv; i += 3) {
      for (int c = 0; c < 3; ++c) inst.triangles.push_back(static_cast<int32_t>(i + c));
    }
  }
  // Skin.
  const auto joints = prim.attributes.find("JOINTS_0");
  const auto weights = prim.attributes.find("WEIGHTS_0");
  if (model.nodes[node].skin >= 0 && joints != prim.attributes.end() && weights != prim.attributes.end()) {
    inst.skin = model.nodes[node].skin;
    const size_t num_slots = model.skins[inst.skin].joints.size();
    PT_ASSIGN_OR_RETURN(const std::vector<double> j, ReadAccessor(model, joints->second, 4, what + " JOINTS_0", nv));
    PT_ASSIGN_OR_RETURN(const std::vector<double> w, ReadAccessor(model, weights->second, 4, what + " WEIGHTS_0", nv));
    if (j.size() != 4 * static_cast<size_t>(nv) || w.size() != j.size()) {
      return Invalid(absl::StrCat(what, ": JOINTS_0 / WEIGHTS_0 do not match POSITION"));
    }
    inst.joints.resize(nv);
    inst.weights.resize(nv);
    for (int64_t v = 0; v < nv; ++v) {
      double sum = 0;
      for (int k = 0; k < 4; ++k) {
        const double wk = w[4 * v + k];
        const double jk = j[4 * v + k];
        if (!std::isfinite(wk) || wk < 0) return Invalid(absl::StrCat(what, ": a skin weight is negative or not finite"));
        if (wk > 0 && !(jk >= 0 && jk < num_slots)) {
          return Invalid(absl::StrCat(what, ": joint ", jk, " is out of the skin's range [0, ", num_slots, ")"));
        }
        inst.joints[v][k] = wk > 0 ? static_cast<int>(jk) : 0;
        inst.weights[v][k] = wk;
        sum += wk;
      }
      if (sum > 0) {
        for (double& wk : inst.weights[v]) wk /= sum;
      }
    }
  }
  *total_vertices += nv;
  *total_faces += static_cast<int64_t>(inst.triangles.size() / 3);
  instances.push_back(std::move(inst));
  return absl::OkStatus();
}

namespace {

bool SkipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
               const unsigned char*, int, void*) {
  return true;  // images are kept as stored (buffer views or URIs), never decoded
}

bool KeepImageUri(const std::string*, const std::string*, const tinygltf::Image*, bool,
                  std::string*, void*) {
  return false;  // write the image's original URI
}

bool NoFileExists(const std::string&, void*) { return false; }
std::string SamePath(const std::string& path, void*) { return path; }
bool NoReadFile(std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
  if (err) *err = absl::StrCat("external file '", path, "' is not allowed here");
  return false;
}
bool NoWriteFile(std::string*, const std::string&, const std::vector<unsigned char>&, void*) {
  return false;
}

absl::StatusOr<std::unique_ptr<GltfScene::Data>> ParseModel(absl::string_view bytes,
                                                           const std::string& base_dir,
                                                           const MeshLimits& limits) {
  if (static_cast<int64_t>(bytes.size()) > kMaxGltfBytes) {
    return absl::ResourceExhaustedError(absl::StrCat("glTF: ", bytes.size(), " bytes; at most ", kMaxGltfBytes));
  }
  auto data = std::make_unique<GltfScene::Data>();
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(SkipImage, nullptr);
  if (base_dir.empty()) {
    loader.SetFsCallbacks({NoFileExists, SamePath, NoReadFile, NoWriteFile, nullptr});
  }
  std::string err, warn;
  bool ok = false;
  try {
    if (absl::StartsWith(bytes, "glTF")) {
      ok = loader.LoadBinaryFromMemory(&data->model, &err, &warn,
                                       reinterpret_cast<const unsigned char*>(bytes.data()),
                                       static_cast<unsigned int>(bytes.size()), base_dir);
    } else {
      ok = loader.LoadASCIIFromString(&data->model, &err, &warn, bytes.data(),
                                      static_cast<unsigned int>(bytes.size()), base_dir);
    }
  } catch (const std::exception& e) {
    return Invalid(e.what());
  }
  if (!ok) return Invalid(err.empty() ? "not a glTF file" : absl::StripAsciiWhitespace(err));
  PT_RETURN_IF_ERROR(data->Build(limits));
  for (const tinygltf::Animation& anim : data->model.animations) {
    double duration = 0;
    for (const tinygltf::AnimationSampler& s : anim.samplers) {
      PT_ASSIGN_OR_RETURN(const std::vector<double> times,
                          ReadAccessor(data->model, s.input, 1, "animation input", 1 << 24));
      for (double t : times) {
        if (!std::isfinite(t)) return Invalid("an animation time is not finite");
        duration = std::max(duration, t);
      }
    }
    data->durations.push_back(duration);
  }
  return data;
}

// Samples one animation channel's values (`components` per key) at time `t`.
absl::StatusOr<std::vector<double>> SampleChannel(const tinygltf::Model& m,
                                                  const tinygltf::AnimationSampler& s,
                                                  int components, double t) {
  PT_ASSIGN_OR_RETURN(const std::vector<double> times, ReadAccessor(m, s.input, 1, "animation input", 1 << 24));
  const bool cubic = s.interpolation == "CUBICSPLINE";
  PT_ASSIGN_OR_RETURN(const std::vector<double> values,
                      ReadAccessor(m, s.output, components, "animation output", (cubic ? 3 : 1) << 24));
  const size_t keys = times.size();
  if (keys == 0 || values.size() != keys * components * (cubic ? 3 : 1)) {
    return Invalid("an animation sampler's input and output do not match");
  }
  auto value = [&](size_t k) {
    const size_t at = (cubic ? 3 * k + 1 : k) * components;  // cubic: in-tangent, value, out-tangent
    return std::vector<double>(values.begin() + at, values.begin() + at + components);
  };
  if (t <= times.front() || keys == 1) return value(0);
  if (t >= times.back()) return value(keys - 1);
  const size_t hi = std::upper_bound(times.begin(), times.end(), t) - times.begin();
  const size_t lo = hi - 1;
  if (s.interpolation == "STEP" || times[hi] <= times[lo]) return value(lo);
  const double u = (t - times[lo]) / (times[hi] - times[lo]);
  std::vector<double> a = value(lo), b = value(hi);
  if (components == 4) {  // rotation: slerp
    const Eigen::Quaterniond qa(a[3], a[0], a[1], a[2]), qb(b[3], b[0], b[1], b[2]);
    const Eigen::Quaterniond q = qa.normalized().slerp(u, qb.normalized());
    return std::vector<double>{q.x(), q.y(), q.z(), q.w()};
  }
  for (int c = 0; c < components; ++c) a[c] += u * (b[c] - a[c]);
  return a;
}

// Unit vertex normals of #V by 3 `V` over `triangles` (3 per triangle) as glTF needs them:
// VertexNormals, with +Y where a vertex is on no triangle of non-zero area.
Vertices GltfVertexNormals(const Vertices& V, const std::vector<int32_t>& triangles) {
  const Eigen::Index count = static_cast<Eigen::Index>(triangles.size() / 3);
  Vertices N = VertexNormals(V, Eigen::Map<const Faces>(triangles.data(), count, 3));
  for (Eigen::Index v = 0; v < N.rows(); ++v) {
    if (N.row(v).squaredNorm() == 0.0f) N.row(v) = Eigen::RowVector3f(0, 1, 0);
  }
  return N;
}

// Appends `bytes` to buffer 0 (created when missing), 4-byte aligned, as a new buffer view
// and accessor; returns the accessor's index.
int AppendAccessor(tinygltf::Model& m, const void* bytes, size_t size, size_t count,
                   int component_type, int type, int target) {
  if (m.buffers.empty()) m.buffers.emplace_back();
  std::vector<unsigned char>& data = m.buffers[0].data;
  while (data.size() % 4 != 0) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = size;
  view.target = target;
  data.insert(data.end(), static_cast<const unsigned char*>(bytes),
              static_cast<const unsigned char*>(bytes) + size);
  m.bufferViews.push_back(view);
  tinygltf::Accessor a;
  a.bufferView = static_cast<int>(m.bufferViews.size()) - 1;
  a.byteOffset = 0;
  a.componentType = component_type;
  a.count = count;
  a.type = type;
  m.accessors.push_back(a);
  return static_cast<int>(m.accessors.size()) - 1;
}

void SetBounds(const Vertices& V, tinygltf::Accessor& a) {
  const Eigen::RowVector3f lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  a.minValues = {lo.x(), lo.y(), lo.z()};
  a.maxValues = {hi.x(), hi.y(), hi.z()};
}

// Stores #V by 3 `V` into float VEC3 accessor `index` in place when it is one, else into a
// new accessor; returns the accessor now holding V.
int StoreVec3(tinygltf::Model& m, int index, const Vertices& V, int target) {
  const tinygltf::Accessor& a = m.accessors[index];
  absl::StatusOr<AccessorSpan> span = SpanOf(m, index, 3, "");
  if (span.ok() && span->buffer >= 0 && a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT &&
      a.count == static_cast<size_t>(V.rows())) {
    unsigned char* base = m.buffers[span->buffer].data.data() + span->offset;
    for (int64_t v = 0; v < V.rows(); ++v) std::memcpy(base + v * span->stride, V.row(v).data(), 12);
    return index;
  }
  return AppendAccessor(m, V.data(), V.size() * sizeof(float), V.rows(),
                        TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, target);
}

absl::StatusOr<std::string> Serialize(const tinygltf::Model& m, bool binary) {
  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(KeepImageUri, nullptr);
  std::ostringstream out;
  try {
    if (!writer.WriteGltfSceneToStream(&m, out, /*prettyPrint=*/!binary, /*writeBinary=*/binary)) {
      return absl::InternalError("glTF: the scene could not be serialised");
    }
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("glTF: ", e.what()));
  }
  return out.str();
}

bool IsGlbPath(absl::string_view path) { return absl::EndsWith(absl::AsciiStrToLower(path), ".glb"); }

}  // namespace

bool IsGltfPath(absl::string_view path) {
  const std::string lower = absl::AsciiStrToLower(path);
  return absl::EndsWith(lower, ".glb") || absl::EndsWith(lower, ".gltf");
}

GltfScene::GltfScene(std::unique_ptr<const Data> data) : data_(std::move(data)) {}
GltfScene::GltfScene(GltfScene&&) noexcept = default;
GltfScene& GltfScene::operator=(GltfScene&&) noexcept = default;
GltfScene::~GltfScene() = default;

absl::StatusOr<GltfScene> GltfScene::Parse(absl::string_view bytes, const std::string& base_dir,
                                           const MeshLimits& limits) {
  PT_ASSIGN_OR_RETURN(std::unique_ptr<Data> data, ParseModel(bytes, base_dir, limits));
  return GltfScene(std::move(data));
}

absl::StatusOr<GltfScene> GltfScene::Read(const std::string& path, const MeshLimits& limits) {
  PT_ASSIGN_OR_RETURN(const std::string bytes, ReadFileBytes(path, kMaxGltfBytes));
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "./" : path.substr(0, slash + 1);
  absl::StatusOr<GltfScene> scene = Parse(bytes, dir, limits);
  if (!scene.ok()) {
    return absl::Status(scene.status().code(), absl::StrCat(path, ": ", scene.status().message()));
  }
  return scene;
}

const Mesh& GltfScene::mesh() const { return data_->mesh; }

bool GltfScene::has_skin() const {
  return std::any_of(data_->instances.begin(), data_->instances.end(),
                     [](const Data::Instance& i) { return i.skin >= 0; });
}

absl::StatusOr<GltfRig> GltfScene::Skin() const {
  const Data& d = *data_;
  const int skin = d.instances.empty() ? -1 : d.instances.front().skin;
  for (const Data::Instance& inst : d.instances) {
    if (skin < 0 || inst.skin != skin) {
      return absl::InvalidArgumentError(
          "glTF: the scene's meshes are not all skinned by one skin, so it holds no single rig");
    }
  }
  if (skin < 0) return absl::InvalidArgumentError("glTF: the scene holds no skinned mesh");
  const std::vector<int>& nodes = d.model.skins[skin].joints;
  const std::vector<Matrix4> world = d.WorldTransforms(d.RestTrs());
  GltfRig rig;
  const int num_joints = static_cast<int>(nodes.size());
  rig.joints.resize(num_joints, 3);
  for (int j = 0; j < num_joints; ++j) {
    const tinygltf::Node& node = d.model.nodes[nodes[j]];
    rig.joint_names.push_back(node.name.empty() ? absl::StrCat("node ", nodes[j]) : node.name);
    rig.joints.row(j) = world[nodes[j]].block<3, 1>(0, 3).cast<float>().transpose();
    int parent = -1;
    for (int a = d.node_parent[nodes[j]]; a >= 0 && parent < 0; a = d.node_parent[a]) {
      const auto it = std::find(nodes.begin(), nodes.end(), a);
      if (it != nodes.end()) parent = static_cast<int>(it - nodes.begin());
    }
    rig.parents.push_back(parent);
  }
  rig.weights = Eigen::MatrixXf::Zero(d.mesh.num_vertices(), num_joints);
  for (const Data::Instance& inst : d.instances) {
    for (int64_t v = 0; v < inst.stored.rows(); ++v) {
      const int64_t row = inst.first_vertex + v;
      const std::array<double, 4>& w = inst.weights[v];
      const double sum = w[0] + w[1] + w[2] + w[3];
      if (sum <= 0) {
        Eigen::Index nearest = 0;
        (rig.joints.rowwise() - d.mesh.V.row(row)).rowwise().squaredNorm().minCoeff(&nearest);
        rig.weights(row, nearest) = 1.0f;
        continue;
      }
      for (int k = 0; k < 4; ++k) {
        rig.weights(row, inst.joints[v][k]) += static_cast<float>(w[k] / sum);
      }
    }
  }
  return rig;
}

int GltfScene::num_animations() const { return static_cast<int>(data_->durations.size()); }

double GltfScene::AnimationDuration(int a) const {
  return a >= 0 && a < num_animations() ? data_->durations[a] : 0.0;
}

absl::StatusOr<Mesh> GltfScene::Posed(int a, double seconds) const {
  if (a < 0 || a >= num_animations()) {
    return absl::InvalidArgumentError(absl::StrCat("glTF: animation ", a, " does not exist (the file has ",
                                                   num_animations(), ")"));
  }
  const tinygltf::Model& m = data_->model;
  const tinygltf::Animation& anim = m.animations[a];
  std::vector<Trs> trs = data_->RestTrs();
  const double t = std::clamp(seconds, 0.0, data_->durations[a]);
  for (const tinygltf::AnimationChannel& c : anim.channels) {
    if (c.target_node < 0 || c.target_node >= static_cast<int>(trs.size()) || c.sampler < 0 ||
        c.sampler >= static_cast<int>(anim.samplers.size()) || trs[c.target_node].has_matrix) {
      continue;  // morph weights, pointers, or channels that glTF does not allow
    }
    const int components = c.target_path == "rotation" ? 4 : 3;
    if (c.target_path != "translation" && c.target_path != "rotation" && c.target_path != "scale") continue;
    PT_ASSIGN_OR_RETURN(const std::vector<double> v, SampleChannel(m, anim.samplers[c.sampler], components, t));
    Trs& node = trs[c.target_node];
    if (c.target_path == "translation") node.t = {v[0], v[1], v[2]};
    if (c.target_path == "scale") node.s = {v[0], v[1], v[2]};
    if (c.target_path == "rotation") node.r = Eigen::Quaterniond(v[3], v[0], v[1], v[2]);
  }
  Mesh posed = data_->PosedMesh(data_->WorldTransforms(trs));
  if (!posed.V.allFinite()) return Invalid(absl::StrCat("animation ", a, " gives non-finite positions"));
  return posed;
}

absl::Status GltfScene::WriteWithVertices(const std::string& path, const Vertices& V) const {
  if (V.rows() != data_->mesh.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat("glTF: ", V.rows(), " vertices for a scene of ",
                                                   data_->mesh.num_vertices()));
  }
  tinygltf::Model m = data_->model;
  const std::vector<Matrix4> world = data_->WorldTransforms(data_->RestTrs());
  std::vector<int> stored_as(m.accessors.size(), -1);  // first instance wins a shared accessor
  for (const Data::Instance& inst : data_->instances) {
    if (stored_as[inst.position_accessor] >= 0) continue;
    Vertices local(inst.stored.rows(), 3);
    for (int64_t v = 0; v < local.rows(); ++v) {
      const Matrix4 t = data_->VertexTransform(inst, v, world);
      const Eigen::Matrix3d linear = t.topLeftCorner<3, 3>();
      if (!(std::abs(linear.determinant()) > 1e-12)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "glTF: vertex ", inst.first_vertex + v, " has a singular node or skin transform"));
      }
      const Eigen::Vector3d p = V.row(inst.first_vertex + v).cast<double>().transpose();
      local.row(v) = (linear.inverse() * (p - t.topRightCorner<3, 1>())).cast<float>().transpose();
    }
    tinygltf::Primitive& prim = m.meshes[inst.mesh].primitives[inst.primitive];
    const int positions = StoreVec3(m, inst.position_accessor, local, TINYGLTF_TARGET_ARRAY_BUFFER);
    SetBounds(local, m.accessors[positions]);
    prim.attributes["POSITION"] = positions;
    stored_as[inst.position_accessor] = positions;
    if (inst.normal_accessor >= 0) {
      prim.attributes["NORMAL"] = StoreVec3(m, inst.normal_accessor, GltfVertexNormals(local, inst.triangles),
                                            TINYGLTF_TARGET_ARRAY_BUFFER);
    }
    prim.attributes.erase("TANGENT");
  }
  PT_ASSIGN_OR_RETURN(const std::string bytes, Serialize(m, IsGlbPath(path)));
  return WriteFileAtomically(path, bytes);
}

absl::Status WriteGltf(const std::string& path, const Mesh& mesh, const GltfRig* rig,
                       const Eigen::Matrix3f& to_y_up) {
  PT_RETURN_IF_ERROR(mesh.Validate({.max_vertices = std::numeric_limits<int64_t>::max(),
                                    .max_faces = std::numeric_limits<int64_t>::max()}));
  const int64_t nv = mesh.num_vertices();
  const int k = rig ? static_cast<int>(rig->joint_names.size()) : 0;
  if (rig) {
    if (k == 0 || k > 65535 || static_cast<int>(rig->parents.size()) != k || rig->joints.rows() != k ||
        rig->weights.rows() != nv || rig->weights.cols() != k || !rig->joints.allFinite() ||
        !rig->weights.allFinite()) {
      return absl::InvalidArgumentError("glTF: the rig does not match the mesh");
    }
    for (int j = 0; j < k; ++j) {  // parents in range and no cycles
      int up = rig->parents[j], steps = 0;
      while (up >= 0 && up < k && steps++ <= k) up = rig->parents[up];
      if (up >= k || up < -1 || steps > k) return absl::InvalidArgumentError("glTF: the rig's parents are not a tree");
    }
  }
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "posetransfer";
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  const int positions = AppendAccessor(m, mesh.V.data(), mesh.V.size() * sizeof(float), nv,
                                       TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                       TINYGLTF_TARGET_ARRAY_BUFFER);
  SetBounds(mesh.V, m.accessors[positions]);
  prim.attributes["POSITION"] = positions;
  std::vector<int32_t> triangles(mesh.F.data(), mesh.F.data() + mesh.F.size());
  const Vertices normals = GltfVertexNormals(mesh.V, triangles);
  prim.attributes["NORMAL"] = AppendAccessor(m, normals.data(), normals.size() * sizeof(float), nv,
                                             TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                             TINYGLTF_TARGET_ARRAY_BUFFER);
  prim.indices = AppendAccessor(m, mesh.F.data(), mesh.F.size() * sizeof(int32_t), mesh.F.size(),
                                TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                                TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  tinygltf::Node root, mesh_node;
  root.name = "posetransfer";
  const Eigen::Quaternionf q(to_y_up);
  if (!to_y_up.isIdentity(1e-6f)) root.rotation = {q.x(), q.y(), q.z(), q.w()};
  root.children.push_back(1);
  std::vector<tinygltf::Node> joint_nodes;  // nodes 2..2+K-1
  mesh_node.name = "mesh";
  mesh_node.mesh = 0;
  if (rig) {
    // JOINTS_0 / WEIGHTS_0: the 4 largest weights per vertex, renormalised.
    std::vector<uint16_t> joint_slots(4 * nv, 0);
    std::vector<float> weights(4 * nv, 0.f);
    std::vector<int> order(k);
    const int first_root = static_cast<int>(std::find(rig->parents.begin(), rig->parents.end(), -1) - rig->parents.begin());
    for (int64_t v = 0; v < nv; ++v) {
      std::iota(order.begin(), order.end(), 0);
      const int top = std::min(4, k);
      std::partial_sort(order.begin(), order.begin() + top, order.end(),
                        [&](int a, int b) { return rig->weights(v, a) > rig->weights(v, b); });
      float sum = 0;
      for (int i = 0; i < top; ++i) sum += std::max(0.f, rig->weights(v, order[i]));
      for (int i = 0; i < top; ++i) {
        joint_slots[4 * v + i] = static_cast<uint16_t>(order[i]);
        weights[4 * v + i] = sum > 0 ? std::max(0.f, rig->weights(v, order[i])) / sum : 0.f;
      }
      if (sum <= 0) {
        joint_slots[4 * v] = static_cast<uint16_t>(first_root);
        weights[4 * v] = 1.f;
      }
    }
    prim.attributes["JOINTS_0"] = AppendAccessor(m, joint_slots.data(), joint_slots.size() * 2, nv,
                                                 TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                                 TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.attributes["WEIGHTS_0"] = AppendAccessor(m, weights.data(), weights.size() * 4, nv,
                                                  TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4,
                                                  TINYGLTF_TARGET_ARRAY_BUFFER);
    // Joint nodes 2..2+K-1 at the rig's positions; inverse binds in the mesh's frame (the
    // root node's rotation applies to the joints, so it reaches the skinned mesh too).
    tinygltf::Skin skin;
    std::vector<float> ibm(16 * k, 0.f);
    for (int j = 0; j < k; ++j) {
      const int parent = rig->parents[j];
      tinygltf::Node joint;
      joint.name = rig->joint_names[j];
      const Eigen::RowVector3f offset =
          parent < 0 ? Eigen::RowVector3f(rig->joints.row(j))
                     : Eigen::RowVector3f(rig->joints.row(j) - rig->joints.row(parent));
      joint.translation = {offset.x(), offset.y(), offset.z()};
      for (int c = 0; c < k; ++c) {
        if (rig->parents[c] == j) joint.children.push_back(2 + c);
      }
      if (parent < 0) root.children.push_back(2 + j);
      joint_nodes.push_back(joint);
      skin.joints.push_back(2 + j);
      for (int d = 0; d < 4; ++d) ibm[16 * j + 5 * d] = 1.f;  // column-major identity
      for (int c = 0; c < 3; ++c) ibm[16 * j + 12 + c] = -rig->joints(j, c);
    }
    skin.skeleton = 2 + first_root;
    skin.inverseBindMatrices = AppendAccessor(m, ibm.data(), ibm.size() * 4, k,
                                              TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, 0);
    m.skins.push_back(skin);
    mesh_node.skin = 0;
  }
  m.nodes = {root, mesh_node};
  m.nodes.insert(m.nodes.end(), joint_nodes.begin(), joint_nodes.end());
  tinygltf::Mesh gmesh;
  gmesh.name = "mesh";
  gmesh.primitives.push_back(prim);
  m.meshes.push_back(gmesh);
  tinygltf::Scene scene;
  scene.nodes = {0};
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  PT_ASSIGN_OR_RETURN(const std::string bytes, Serialize(m, IsGlbPath(path)));
  return WriteFileAtomically(path, bytes);
}

}  // namespace posetransfer::pipeline
