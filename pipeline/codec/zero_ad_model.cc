#include "pipeline/codec/zero_ad_model.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::pipeline {
namespace {

// Reads little-endian values from a byte string (the host is little-endian, as for PLY),
// failing instead of reading past the end.
class ByteReader {
 public:
  ByteReader(absl::string_view bytes, absl::string_view what) : bytes_(bytes), what_(what) {}

  size_t remaining() const { return bytes_.size() - offset_; }

  absl::Status Need(size_t n) const {
    if (n > remaining()) return absl::InvalidArgumentError(absl::StrCat(what_, " is truncated"));
    return absl::OkStatus();
  }
  absl::StatusOr<uint32_t> U32() { return Raw<uint32_t>(); }
  absl::StatusOr<uint16_t> U16() { return Raw<uint16_t>(); }
  absl::StatusOr<uint8_t> U8() { return Raw<uint8_t>(); }
  absl::StatusOr<float> Float() {
    absl::StatusOr<float> f = Raw<float>();
    if (f.ok() && !std::isfinite(*f)) {
      return absl::InvalidArgumentError(absl::StrCat(what_, " holds a non-finite number"));
    }
    return f;
  }
  absl::StatusOr<Eigen::Vector3f> Vector3() {
    Eigen::Vector3f v;
    for (int i = 0; i < 3; ++i) {
      absl::StatusOr<float> f = Float();
      if (!f.ok()) return f.status();
      v[i] = *f;
    }
    return v;
  }
  absl::StatusOr<BoneState> State() {
    absl::StatusOr<Eigen::Vector3f> t = Vector3();
    if (!t.ok()) return t.status();
    float q[4];  // x, y, z, w
    for (float& c : q) {
      absl::StatusOr<float> f = Float();
      if (!f.ok()) return f.status();
      c = *f;
    }
    BoneState state;
    state.translation = *t;
    state.rotation = Eigen::Quaternionf(q[3], q[0], q[1], q[2]);
    const float norm = state.rotation.norm();
    if (!(norm > 1e-6f)) {
      return absl::InvalidArgumentError(absl::StrCat(what_, " holds a zero rotation"));
    }
    state.rotation.normalize();
    return state;
  }
  absl::StatusOr<std::string> String(size_t length) {
    PT_RETURN_IF_ERROR(Need(length));
    std::string text(bytes_.substr(offset_, length));
    offset_ += length;
    return text;
  }
  absl::Status Skip(size_t n) {
    PT_RETURN_IF_ERROR(Need(n));
    offset_ += n;
    return absl::OkStatus();
  }

  // Reads the 12-byte header: `magic`, a version in [min_version, max_version] and the
  // size of the rest, which must match the bytes that follow.
  absl::StatusOr<uint32_t> Header(absl::string_view magic, uint32_t min_version,
                                  uint32_t max_version) {
    if (bytes_.size() < 12 || bytes_.substr(0, 4) != magic) {
      return absl::InvalidArgumentError(absl::StrCat("not a ", what_, " (no '", magic, "')"));
    }
    offset_ = 4;
    const uint32_t version = *U32();
    const uint32_t size = *U32();
    if (version < min_version || version > max_version) {
      return absl::InvalidArgumentError(
          absl::StrCat(what_, " version ", version, " is not supported (", min_version, "-",
                       max_version, ")"));
    }
    if (size != remaining()) {
      return absl::InvalidArgumentError(absl::StrCat(what_, " says it holds ", size,
                                                     " bytes after its header, but has ",
                                                     remaining()));
    }
    return version;
  }

 private:
  template <typename T>
  absl::StatusOr<T> Raw() {
    PT_RETURN_IF_ERROR(Need(sizeof(T)));
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }

  absl::string_view bytes_;
  absl::string_view what_;
  size_t offset_ = 0;
};

// Bytes of one PMD vertex after its position: normal, `uv_sets` UV pairs, 4 bone bytes
// and 4 weights.
size_t VertexTailBytes(uint32_t uv_sets) { return 12 + 8 * size_t{uv_sets}; }

Eigen::Matrix3f RotationMatrix(const BoneState& s) { return s.rotation.toRotationMatrix(); }

// InvalidArgument unless `pose` holds one state per bone of `model`.
absl::Status CheckPoseSize(const ZeroAdModel& model, const std::vector<BoneState>& pose) {
  if (pose.size() == model.bind_states.size()) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("a pose of ", pose.size(),
                                                 " bones for a model of ",
                                                 model.bind_states.size()));
}

}  // namespace

absl::StatusOr<ZeroAdModel> ParseZeroAdModel(absl::string_view bytes, const MeshLimits& limits) {
  ByteReader in(bytes, "PMD model");
  PT_ASSIGN_OR_RETURN(const auto version, in.Header("PSMD", 3, 4));
  PT_ASSIGN_OR_RETURN(const auto num_vertices, in.U32());
  uint32_t uv_sets = 1;
  if (version >= 4) {
    PT_ASSIGN_OR_RETURN(const auto sets, in.U32());
    uv_sets = sets;
  }
  // Refuse counts the body cannot hold before allocating for them.
  const size_t vertex_bytes = 12 + VertexTailBytes(uv_sets) + 4 + 16;
  if (uv_sets > 64 || num_vertices > in.remaining() / vertex_bytes) {
    return absl::InvalidArgumentError("PMD model is truncated (vertices)");
  }
  PT_RETURN_IF_ERROR(CheckMeshSize(num_vertices, 0, limits));
  ZeroAdModel model;
  model.mesh.V.resize(num_vertices, 3);
  std::vector<std::array<int, 4>> bones(num_vertices);
  std::vector<std::array<float, 4>> weights(num_vertices);
  for (uint32_t v = 0; v < num_vertices; ++v) {
    PT_ASSIGN_OR_RETURN(const auto p, in.Vector3());
    model.mesh.V.row(v) = p.transpose();
    PT_RETURN_IF_ERROR(in.Skip(VertexTailBytes(uv_sets)));
    for (int k = 0; k < 4; ++k) {
      PT_ASSIGN_OR_RETURN(const auto b, in.U8());
      bones[v][k] = b == 0xFF ? -1 : b;
    }
    for (int k = 0; k < 4; ++k) {
      PT_ASSIGN_OR_RETURN(const auto w, in.Float());
      weights[v][k] = w;
    }
  }
  PT_ASSIGN_OR_RETURN(const auto num_faces, in.U32());
  if (num_faces > in.remaining() / 6) return absl::InvalidArgumentError("PMD model is truncated (faces)");
  PT_RETURN_IF_ERROR(CheckMeshSize(num_vertices, num_faces, limits));
  model.mesh.F.resize(num_faces, 3);
  for (uint32_t f = 0; f < num_faces; ++f) {
    for (int k = 0; k < 3; ++k) {
      PT_ASSIGN_OR_RETURN(const auto index, in.U16());
      model.mesh.F(f, k) = index;
    }
  }
  PT_ASSIGN_OR_RETURN(const auto num_bones, in.U32());
  if (num_bones > in.remaining() / 28) return absl::InvalidArgumentError("PMD model is truncated (bones)");
  model.bind_states.reserve(num_bones);
  for (uint32_t b = 0; b < num_bones; ++b) {
    PT_ASSIGN_OR_RETURN(const BoneState state, in.State());
    model.bind_states.push_back(state);
  }
  PT_ASSIGN_OR_RETURN(const auto num_props, in.U32());
  for (uint32_t p = 0; p < num_props; ++p) {
    PT_ASSIGN_OR_RETURN(const auto length, in.U32());
    PropPoint point;
    PT_ASSIGN_OR_RETURN(point.name, in.String(length));
    PT_ASSIGN_OR_RETURN(point.state, in.State());
    PT_ASSIGN_OR_RETURN(const auto bone, in.U8());
    point.bone = bone == 0xFF ? -1 : bone;
    if (point.bone >= static_cast<int>(num_bones)) {
      return absl::InvalidArgumentError(absl::StrCat("PMD prop point '", point.name,
                                                     "' names bone ", point.bone, " of ",
                                                     num_bones));
    }
    model.prop_points.push_back(std::move(point));
  }
  if (in.remaining() != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("PMD model has ", in.remaining(), " bytes after its prop points"));
  }
  if (num_bones > 0) {
    for (uint32_t v = 0; v < num_vertices; ++v) {
      float total = 0.0f;
      for (int k = 0; k < 4; ++k) {
        if (bones[v][k] < 0) {
          weights[v][k] = 0.0f;
          continue;
        }
        if (bones[v][k] >= static_cast<int>(num_bones) || weights[v][k] < 0.0f) {
          return absl::InvalidArgumentError(absl::StrCat(
              "PMD vertex ", v, " has bone ", bones[v][k], " (of ", num_bones,
              ") with weight ", weights[v][k]));
        }
        total += weights[v][k];
      }
      if (!(total > 0.0f)) {
        return absl::InvalidArgumentError(absl::StrCat("PMD vertex ", v, " has no bone weight"));
      }
      for (float& w : weights[v]) w /= total;
    }
    model.bones = std::move(bones);
    model.weights = std::move(weights);
  }
  PT_RETURN_IF_ERROR(model.mesh.Validate(limits));
  return model;
}

absl::StatusOr<ZeroAdAnimation> ParseZeroAdAnimation(absl::string_view bytes) {
  ByteReader in(bytes, "PSA animation");
  PT_RETURN_IF_ERROR(in.Header("PSSA", 1, 1).status());
  PT_ASSIGN_OR_RETURN(const auto name_length, in.U32());
  PT_RETURN_IF_ERROR(in.Skip(name_length));
  PT_RETURN_IF_ERROR(in.Skip(4));  // frame length, unused
  PT_ASSIGN_OR_RETURN(const auto num_bones, in.U32());
  PT_ASSIGN_OR_RETURN(const auto num_frames, in.U32());
  if (num_bones == 0 || num_frames == 0) {
    return absl::InvalidArgumentError("PSA animation has no bones or no frames");
  }
  if (uint64_t{num_bones} * num_frames * 28 != in.remaining()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "PSA animation of ", num_frames, " frames of ", num_bones, " bones needs ",
        uint64_t{num_bones} * num_frames * 28, " bytes of bone states, has ", in.remaining()));
  }
  ZeroAdAnimation animation;
  animation.num_bones = static_cast<int>(num_bones);
  animation.frames.resize(num_frames);
  for (auto& frame : animation.frames) {
    frame.reserve(num_bones);
    for (uint32_t b = 0; b < num_bones; ++b) {
      PT_ASSIGN_OR_RETURN(const auto state, in.State());
      frame.push_back(state);
    }
  }
  return animation;
}

absl::StatusOr<Vertices> PoseZeroAdModel(const ZeroAdModel& model,
                                         const std::vector<BoneState>& pose) {
  if (model.bind_states.empty()) return model.mesh.V;
  PT_RETURN_IF_ERROR(CheckPoseSize(model, pose));
  // Per bone, the skinning transform S B^-1 as a rotation and a translation.
  const size_t num_bones = pose.size();
  std::vector<Eigen::Matrix3f> R(num_bones);
  std::vector<Eigen::Vector3f> t(num_bones);
  for (size_t b = 0; b < num_bones; ++b) {
    const Eigen::Matrix3f bind_inverse = RotationMatrix(model.bind_states[b]).transpose();
    R[b] = RotationMatrix(pose[b]) * bind_inverse;
    t[b] = pose[b].translation - R[b] * model.bind_states[b].translation;
  }
  Vertices posed(model.mesh.V.rows(), 3);
  for (Eigen::Index v = 0; v < posed.rows(); ++v) {
    const Eigen::Vector3f x = model.mesh.V.row(v).transpose();
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int k = 0; k < 4; ++k) {
      const int b = model.bones[v][k];
      if (b >= 0) sum += model.weights[v][k] * (R[b] * x + t[b]);
    }
    posed.row(v) = sum.transpose();
  }
  return posed;
}

absl::StatusOr<BoneState> PropPointState(const ZeroAdModel& model, absl::string_view name,
                                         const std::vector<BoneState>& pose) {
  const std::vector<BoneState>& bones = pose.empty() ? model.bind_states : pose;
  PT_RETURN_IF_ERROR(CheckPoseSize(model, bones));
  for (const PropPoint& point : model.prop_points) {
    if (point.name != name) continue;
    if (point.bone < 0) return point.state;
    const BoneState& bone = bones[point.bone];
    BoneState state;
    state.rotation = bone.rotation * point.state.rotation;
    state.translation = bone.Apply(point.state.translation);
    return state;
  }
  return absl::NotFoundError(absl::StrCat("the model has no prop point '", name, "'"));
}

}  // namespace posetransfer::pipeline
