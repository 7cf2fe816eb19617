#include "pipeline/codec/draco_codec.h"

#include <algorithm>
#include <cstdint>
#include <exception>
#include <memory>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "draco/attributes/geometry_attribute.h"
#include "draco/attributes/point_attribute.h"
#include "draco/compression/config/compression_shared.h"
#include "draco/compression/decode.h"
#include "draco/compression/expert_encode.h"
#include "draco/core/decoder_buffer.h"
#include "draco/core/encoder_buffer.h"
#include "draco/mesh/mesh.h"
#include "draco/metadata/geometry_metadata.h"
#include "pipeline/common/status_macros.h"

namespace posetransfer::pipeline {
namespace {

constexpr char kNameEntry[] = "name";
constexpr int kMaxAttributeComponents = 127;  // Draco stores the count in an int8.

absl::Status CheckAttributes(const Mesh& mesh, const std::vector<VertexAttribute>& attributes) {
  std::set<std::string> names;
  for (const VertexAttribute& a : attributes) {
    if (a.name.empty() || a.name == kOriginalIndexAttribute || !names.insert(a.name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("attribute name '", a.name, "' is empty, reserved or repeated"));
    }
    if (a.values.rows() != mesh.num_vertices() || a.values.cols() < 1 ||
        a.values.cols() > kMaxAttributeComponents) {
      return absl::InvalidArgumentError(absl::StrCat(
          "attribute '", a.name, "' is ", a.values.rows(), " x ", a.values.cols(),
          "; it needs one row per vertex (", mesh.num_vertices(), ") and 1 to ",
          kMaxAttributeComponents, " columns"));
    }
    if (!a.values.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("attribute '", a.name, "' has non-finite values"));
    }
  }
  return absl::OkStatus();
}

// Adds a per-point attribute with identity mapping, tagged with metadata name `name`
// (none when empty). `values` holds #points x components entries of type T.
template <typename T>
int AddPointAttribute(draco::Mesh* mesh, draco::GeometryAttribute::Type type,
                      draco::DataType data_type, int components, const T* values,
                      const std::string& name) {
  draco::GeometryAttribute attribute;
  attribute.Init(type, nullptr, static_cast<int8_t>(components), data_type,
                 /*normalized=*/false, sizeof(T) * components, /*byte_offset=*/0);
  const int id = mesh->AddAttribute(attribute, /*identity_mapping=*/true, mesh->num_points());
  draco::PointAttribute* added = mesh->attribute(id);
  for (uint32_t p = 0; p < mesh->num_points(); ++p) {
    added->SetAttributeValue(draco::AttributeValueIndex(p), values + size_t{p} * components);
  }
  if (!name.empty()) {
    auto metadata = std::make_unique<draco::AttributeMetadata>();
    metadata->AddEntryString(kNameEntry, name);
    mesh->AddAttributeMetadata(id, std::move(metadata));
  }
  return id;
}

// True when every vertex is a corner of some non-degenerate face: edgebreaker drops the
// others, so meshes with such vertices are written sequentially.
bool AllVerticesOnFaces(const Mesh& mesh) {
  std::vector<bool> used(static_cast<size_t>(mesh.num_vertices()), false);
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const int32_t a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a == b || b == c || a == c) continue;
    used[a] = used[b] = used[c] = true;
  }
  for (bool u : used) {
    if (!u) return false;
  }
  return true;
}

// Reads point `p` of `attribute` as `components` values of type T, refusing what a
// corrupt bitstream can declare: value types other than plain numbers (Draco's bool
// conversion reads arbitrary bytes as bool), mapped indices past the value count, and
// value buffers shorter than the declared layout.
template <typename T>
bool ReadPointValue(const draco::PointAttribute& attribute, int64_t p, int components, T* out) {
  switch (attribute.data_type()) {
    case draco::DT_INT8: case draco::DT_UINT8: case draco::DT_INT16: case draco::DT_UINT16:
    case draco::DT_INT32: case draco::DT_UINT32: case draco::DT_FLOAT32:
    case draco::DT_FLOAT64:
      break;
    default:
      return false;
  }
  if (components < 1 || attribute.num_components() != components) return false;
  const draco::AttributeValueIndex index =
      attribute.mapped_index(draco::PointIndex(static_cast<uint32_t>(p)));
  if (index.value() >= attribute.size() || attribute.buffer() == nullptr) return false;
  const uint64_t end = static_cast<uint64_t>(attribute.byte_offset()) +
                       uint64_t{index.value()} * attribute.byte_stride() +
                       uint64_t(components) * draco::DataTypeLength(attribute.data_type());
  if (end > attribute.buffer()->data_size()) return false;
  return attribute.ConvertValue<T>(index, static_cast<int8_t>(components), out);
}

std::string AttributeName(const draco::Mesh& mesh, const draco::PointAttribute& attribute) {
  const draco::GeometryMetadata* metadata = mesh.GetMetadata();
  if (metadata == nullptr) return "";
  const draco::AttributeMetadata* entry =
      metadata->GetAttributeMetadataByUniqueId(attribute.unique_id());
  std::string name;
  if (entry == nullptr || !entry->GetEntryString(kNameEntry, &name)) return "";
  return name;
}

absl::StatusOr<AttributedMesh> ToAttributedMesh(const draco::Mesh& dm,
                                                const DracoDecodeOptions& options) {
  const int64_t num_points = dm.num_points();
  const int64_t num_faces = dm.num_faces();
  PT_RETURN_IF_ERROR(CheckMeshSize(num_points, num_faces, options.limits));
  const draco::PointAttribute* position =
      dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (position == nullptr || position->num_components() != 3) {
    return absl::InvalidArgumentError("Draco mesh has no 3-component position attribute");
  }

  // Where each decoded point goes: its original index when recorded, else itself.
  std::vector<int64_t> target(static_cast<size_t>(num_points));
  int64_t num_vertices = num_points;
  const draco::PointAttribute* original = nullptr;
  for (int i = 0; i < dm.num_attributes(); ++i) {
    const draco::PointAttribute* a = dm.attribute(i);
    if (a->attribute_type() == draco::GeometryAttribute::GENERIC &&
        AttributeName(dm, *a) == kOriginalIndexAttribute) {
      original = a;
    }
  }
  if (original != nullptr) {
    num_vertices = 0;
    for (int64_t p = 0; p < num_points; ++p) {
      uint32_t index = 0;
      if (!ReadPointValue<uint32_t>(*original, p, 1, &index) ||
          index >= static_cast<uint64_t>(num_points)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "Draco original-index attribute of point ", p, " is out of range"));
      }
      target[p] = index;
      num_vertices = std::max<int64_t>(num_vertices, int64_t{index} + 1);
    }
  } else {
    for (int64_t p = 0; p < num_points; ++p) target[p] = p;
  }

  AttributedMesh out;
  out.mesh.V.resize(num_vertices, 3);
  std::vector<bool> seen(static_cast<size_t>(num_vertices), false);
  for (int64_t p = 0; p < num_points; ++p) {
    float xyz[3];
    if (!ReadPointValue<float>(*position, p, 3, xyz)) {
      return absl::InvalidArgumentError(
          absl::StrCat("Draco position of point ", p, " cannot be read"));
    }
    out.mesh.V.row(target[p]) << xyz[0], xyz[1], xyz[2];
    seen[target[p]] = true;
  }
  for (int64_t v = 0; v < num_vertices; ++v) {
    if (!seen[v]) {
      return absl::InvalidArgumentError(
          absl::StrCat("Draco mesh lacks original vertex ", v));
    }
  }
  out.mesh.F.resize(num_faces, 3);
  for (int64_t f = 0; f < num_faces; ++f) {
    const draco::Mesh::Face& face = dm.face(draco::FaceIndex(static_cast<uint32_t>(f)));
    for (int c = 0; c < 3; ++c) {
      const uint32_t p = face[c].value();
      if (p >= static_cast<uint64_t>(num_points)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "face ", f, " refers to point ", p, " but the mesh has ", num_points));
      }
      out.mesh.F(f, c) = static_cast<int32_t>(target[p]);
    }
  }
  PT_RETURN_IF_ERROR(out.mesh.Validate(options.limits));

  for (int i = 0; i < dm.num_attributes(); ++i) {
    const draco::PointAttribute* a = dm.attribute(i);
    if (a == original || a->attribute_type() != draco::GeometryAttribute::GENERIC) continue;
    std::string name = AttributeName(dm, *a);
    if (name.empty()) continue;
    const int components = a->num_components();
    if (components < 1) continue;
    VertexAttribute attribute{std::move(name), AttributeValues(num_vertices, components)};
    for (int64_t p = 0; p < num_points; ++p) {
      if (!ReadPointValue<float>(*a, p, components, attribute.values.row(target[p]).data())) {
        return absl::InvalidArgumentError(absl::StrCat(
            "Draco attribute '", attribute.name, "' of point ", p, " cannot be read"));
      }
    }
    if (!attribute.values.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("Draco attribute '", attribute.name, "' has non-finite values"));
    }
    out.attributes.push_back(std::move(attribute));
  }
  return out;
}


// Reads a Draco 2.2 mesh header (bitstream specification: header, metadata, connectivity
// header) far enough to learn the counts Draco allocates for before it reads any face.
class HeaderReader {
 public:
  explicit HeaderReader(absl::string_view bytes) : bytes_(bytes) {}
  bool Byte(uint32_t* out) {
    if (at_ >= bytes_.size()) return false;
    *out = static_cast<uint8_t>(bytes_[at_++]);
    return true;
  }
  bool Skip(uint32_t n) {
    if (bytes_.size() - at_ < n) return false;
    at_ += n;
    return true;
  }
  // LEB128 of a 32-bit value (at most 5 bytes).
  bool Varint(uint32_t* out) {
    uint64_t value = 0;
    for (int shift = 0; shift < 35; shift += 7) {
      uint32_t b;
      if (!Byte(&b)) return false;
      value |= static_cast<uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) {
        if (value > UINT32_MAX) return false;
        *out = static_cast<uint32_t>(value);
        return true;
      }
    }
    return false;
  }
  // One metadata element and its sub-elements (nested at most `depth` deep).
  bool SkipMetadata(int depth) {
    uint32_t entries, size, subs;
    if (depth <= 0 || !Varint(&entries)) return false;
    for (uint32_t i = 0; i < entries; ++i) {
      if (!Byte(&size) || !Skip(size) || !Byte(&size) || !Skip(size)) return false;
    }
    if (!Varint(&subs)) return false;
    for (uint32_t i = 0; i < subs; ++i) {
      if (!Byte(&size) || !Skip(size) || !SkipMetadata(depth - 1)) return false;
    }
    return true;
  }

 private:
  absl::string_view bytes_;
  size_t at_ = 0;
};

// InvalidArgument for a mesh header that cannot be read, ResourceExhausted when the counts
// it declares (faces, vertices, Edgebreaker symbols) exceed `limits`. Checked before
// decoding, since Draco sizes its tables from them (a 200-byte stream can ask for 3 GB).
absl::Status CheckDeclaredCounts(absl::string_view bytes, const MeshLimits& limits) {
  HeaderReader r(bytes);
  uint32_t major, minor, type, method, flags_low, flags_high;
  if (!r.Skip(5) || !r.Byte(&major) || !r.Byte(&minor) || !r.Byte(&type) || !r.Byte(&method) ||
      !r.Byte(&flags_low) || !r.Byte(&flags_high)) {
    return absl::InvalidArgumentError("corrupt Draco mesh: truncated header");
  }
  if (major != 2 || minor != 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "Draco bitstream version ", major, ".", minor,
        " is not accepted; re-encode with Draco 1.4 or later (bitstream 2.2)"));
  }
  const auto corrupt = [] {
    return absl::InvalidArgumentError(
        "corrupt Draco mesh: unreadable metadata or connectivity header");
  };
  if (flags_high & 0x80) {  // metadata present
    uint32_t attributes, id;
    if (!r.Varint(&attributes)) return corrupt();
    for (uint32_t i = 0; i < attributes; ++i) {
      if (!r.Varint(&id) || !r.SkipMetadata(/*depth=*/32)) return corrupt();
    }
    if (!r.SkipMetadata(/*depth=*/32)) return corrupt();
  }
  uint32_t faces = 0, vertices = 0, symbols = 0, splits = 0, skipped;
  if (method == 0) {  // sequential: faces, points
    if (!r.Varint(&faces) || !r.Varint(&vertices)) return corrupt();
  } else if (method == 1) {  // Edgebreaker: traversal type, vertices, faces, ...
    if (!r.Byte(&skipped) || !r.Varint(&vertices) || !r.Varint(&faces) || !r.Byte(&skipped) ||
        !r.Varint(&symbols) || !r.Varint(&splits)) {
      return corrupt();
    }
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("corrupt Draco mesh: unknown encoding method ", method));
  }
  if (std::max(faces, symbols) > limits.max_faces) {
    return absl::ResourceExhaustedError(
        absl::StrCat("Draco mesh declares ", std::max(faces, symbols), " faces; at most ",
                     limits.max_faces, " are accepted"));
  }
  if (std::max(vertices, splits) > limits.max_vertices) {
    return absl::ResourceExhaustedError(
        absl::StrCat("Draco mesh declares ", std::max(vertices, splits), " vertices; at most ",
                     limits.max_vertices, " are accepted"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status DracoEncodeOptions::Validate() const {
  if (position_bits < 0 || position_bits > 30) {
    return absl::InvalidArgumentError(
        absl::StrCat("position_bits is ", position_bits, "; use 0 (lossless) or 1..30"));
  }
  if (attribute_bits < 0 || attribute_bits > 30) {
    return absl::InvalidArgumentError(
        absl::StrCat("attribute_bits is ", attribute_bits, "; use 0 (lossless) or 1..30"));
  }
  if (speed < 0 || speed > 10) {
    return absl::InvalidArgumentError(absl::StrCat("speed is ", speed, "; use 0..10"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> EncodeDraco(const Mesh& mesh,
                                        const std::vector<VertexAttribute>& attributes,
                                        const DracoEncodeOptions& options) {
  PT_RETURN_IF_ERROR(options.Validate());
  PT_RETURN_IF_ERROR(mesh.Validate(MeshLimits{.max_vertices = int64_t{1} << 31,
                                              .max_faces = int64_t{1} << 31,
                                              .require_faces = true}));
  PT_RETURN_IF_ERROR(CheckAttributes(mesh, attributes));

  draco::Mesh dm;
  dm.set_num_points(static_cast<uint32_t>(mesh.num_vertices()));
  dm.SetNumFaces(static_cast<size_t>(mesh.num_faces()));
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    dm.SetFace(draco::FaceIndex(static_cast<uint32_t>(f)),
               {draco::PointIndex(static_cast<uint32_t>(mesh.F(f, 0))),
                draco::PointIndex(static_cast<uint32_t>(mesh.F(f, 1))),
                draco::PointIndex(static_cast<uint32_t>(mesh.F(f, 2)))});
  }
  const int position_id =
      AddPointAttribute(&dm, draco::GeometryAttribute::POSITION, draco::DT_FLOAT32, 3,
                        mesh.V.data(), /*name=*/"");
  std::vector<int> attribute_ids;
  for (const VertexAttribute& a : attributes) {
    attribute_ids.push_back(AddPointAttribute(&dm, draco::GeometryAttribute::GENERIC,
                                              draco::DT_FLOAT32,
                                              static_cast<int>(a.values.cols()),
                                              a.values.data(), a.name));
  }
  const bool edgebreaker =
      options.method == DracoMethod::kEdgebreaker && AllVerticesOnFaces(mesh);
  if (edgebreaker) {
    std::vector<uint32_t> index(static_cast<size_t>(mesh.num_vertices()));
    for (size_t i = 0; i < index.size(); ++i) index[i] = static_cast<uint32_t>(i);
    AddPointAttribute(&dm, draco::GeometryAttribute::GENERIC, draco::DT_UINT32, 1,
                      index.data(), kOriginalIndexAttribute);
  }

  draco::ExpertEncoder encoder(dm);
  encoder.SetEncodingMethod(edgebreaker ? draco::MESH_EDGEBREAKER_ENCODING
                                        : draco::MESH_SEQUENTIAL_ENCODING);
  encoder.SetSpeedOptions(options.speed, options.speed);
  if (options.position_bits > 0) {
    encoder.SetAttributeQuantization(position_id, options.position_bits);
  }
  if (options.attribute_bits > 0) {
    for (int id : attribute_ids) encoder.SetAttributeQuantization(id, options.attribute_bits);
  }
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodeToBuffer(&buffer);
  if (!status.ok()) {
    return absl::InternalError(absl::StrCat("Draco encoding failed: ", status.error_msg()));
  }
  return std::string(buffer.data(), buffer.size());
}

absl::StatusOr<AttributedMesh> DecodeDraco(absl::string_view bytes,
                                           const DracoDecodeOptions& options) {
  if (bytes.empty()) return absl::InvalidArgumentError("Draco input is empty");
  if (static_cast<int64_t>(bytes.size()) > options.max_bytes) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "Draco input is ", bytes.size(), " bytes; at most ", options.max_bytes,
        " are accepted"));
  }
  try {
    draco::DecoderBuffer buffer;
    buffer.Init(bytes.data(), bytes.size());
    auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
    if (!type.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("not a Draco bitstream: ", type.status().error_msg()));
    }
    if (type.value() != draco::TRIANGULAR_MESH) {
      return absl::InvalidArgumentError(
          "Draco input is a point cloud; a triangle mesh is needed");
    }
    PT_RETURN_IF_ERROR(CheckDeclaredCounts(bytes, options.limits));
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("corrupt Draco mesh: ", decoded.status().error_msg()));
    }
    return ToAttributedMesh(*decoded.value(), options);
  } catch (const std::bad_alloc&) {
    return absl::InvalidArgumentError("corrupt Draco mesh: declared sizes are implausible");
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("corrupt Draco mesh: ", e.what()));
  }
}

}  // namespace posetransfer::pipeline
