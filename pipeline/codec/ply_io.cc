#include "pipeline/codec/ply_io.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace posetransfer::pipeline {
namespace {

enum class Format { kAscii, kLittleEndian, kBigEndian };

struct Property {
  std::string name;
  int type_size = 0;       // bytes of the value (or of list items)
  char type_kind = 'f';    // 'i' signed, 'u' unsigned, 'f' floating point
  bool is_list = false;
  int count_size = 0;      // bytes of a list's count
  char count_kind = 'u';
};

struct Element {
  std::string name;
  int64_t count = 0;
  std::vector<Property> properties;
};

bool ParseType(absl::string_view t, int* size, char* kind) {
  struct Entry { absl::string_view a, b; int size; char kind; };
  static constexpr Entry kTypes[] = {
      {"char", "int8", 1, 'i'},    {"uchar", "uint8", 1, 'u'},  {"short", "int16", 2, 'i'},
      {"ushort", "uint16", 2, 'u'}, {"int", "int32", 4, 'i'},   {"uint", "uint32", 4, 'u'},
      {"float", "float32", 4, 'f'}, {"double", "float64", 8, 'f'}};
  for (const Entry& e : kTypes) {
    if (t == e.a || t == e.b) {
      *size = e.size;
      *kind = e.kind;
      return true;
    }
  }
  return false;
}

// Reads values from the body, in ascii or binary.
class BodyReader {
 public:
  BodyReader(absl::string_view body, Format format) : body_(body), format_(format) {
    if (format_ == Format::kAscii) {
      tokens_ = absl::StrSplit(body_, absl::ByAnyChar(" \t\r\n"), absl::SkipEmpty());
    }
  }

  int64_t remaining_bytes() const { return static_cast<int64_t>(body_.size() - offset_); }
  int64_t remaining_tokens() const { return static_cast<int64_t>(tokens_.size() - token_); }

  absl::StatusOr<double> Read(int size, char kind) {
    if (format_ == Format::kAscii) {
      if (token_ >= tokens_.size()) return absl::InvalidArgumentError("PLY body is truncated");
      double value = 0.0;
      if (!absl::SimpleAtod(tokens_[token_], &value)) {
        return absl::InvalidArgumentError(
            absl::StrCat("PLY body has a bad number '", tokens_[token_], "'"));
      }
      ++token_;
      return value;
    }
    if (offset_ + size > body_.size()) {
      return absl::InvalidArgumentError("PLY body is truncated");
    }
    unsigned char raw[8];
    std::memcpy(raw, body_.data() + offset_, size);
    offset_ += size;
    if (format_ == Format::kBigEndian) std::reverse(raw, raw + size);
    switch (kind) {
      case 'f': {
        if (size == 4) {
          float f;
          std::memcpy(&f, raw, 4);
          return f;
        }
        double d;
        std::memcpy(&d, raw, 8);
        return d;
      }
      case 'i': {
        int64_t v = 0;
        if (size == 1) v = static_cast<int8_t>(raw[0]);
        if (size == 2) { int16_t s; std::memcpy(&s, raw, 2); v = s; }
        if (size == 4) { int32_t s; std::memcpy(&s, raw, 4); v = s; }
        return static_cast<double>(v);
      }
      default: {
        uint64_t v = 0;
        if (size == 1) v = raw[0];
        if (size == 2) { uint16_t s; std::memcpy(&s, raw, 2); v = s; }
        if (size == 4) { uint32_t s; std::memcpy(&s, raw, 4); v = s; }
        return static_cast<double>(v);
      }
    }
  }

 private:
  absl::string_view body_;
  Format format_;
  size_t offset_ = 0;
  std::vector<absl::string_view> tokens_;
  size_t token_ = 0;
};

absl::Status HeaderError(absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("PLY header: ", what));
}

}  // namespace

absl::StatusOr<Mesh> ParsePly(absl::string_view bytes) {
  const size_t end = bytes.find("end_header");
  if (!absl::StartsWith(bytes, "ply") || end == absl::string_view::npos) {
    return HeaderError("missing 'ply' magic or 'end_header'");
  }
  size_t body_start = bytes.find('\n', end);
  body_start = body_start == absl::string_view::npos ? bytes.size() : body_start + 1;

  Format format = Format::kAscii;
  bool have_format = false;
  std::vector<Element> elements;
  for (absl::string_view line : absl::StrSplit(bytes.substr(0, end), '\n')) {
    std::vector<absl::string_view> t =
        absl::StrSplit(absl::StripAsciiWhitespace(line), ' ', absl::SkipEmpty());
    if (t.empty() || t[0] == "ply" || t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "format" && t.size() >= 2) {
      have_format = true;
      if (t[1] == "ascii") format = Format::kAscii;
      else if (t[1] == "binary_little_endian") format = Format::kLittleEndian;
      else if (t[1] == "binary_big_endian") format = Format::kBigEndian;
      else return HeaderError(absl::StrCat("unknown format '", t[1], "'"));
    } else if (t[0] == "element" && t.size() == 3) {
      Element e;
      e.name = std::string(t[1]);
      if (!absl::SimpleAtoi(t[2], &e.count) || e.count < 0) {
        return HeaderError(absl::StrCat("bad element count '", t[2], "'"));
      }
      elements.push_back(std::move(e));
    } else if (t[0] == "property" && !elements.empty()) {
      Property p;
      bool ok = false;
      if (t.size() == 5 && t[1] == "list") {
        p.is_list = true;
        ok = ParseType(t[2], &p.count_size, &p.count_kind) && p.count_kind != 'f' &&
             ParseType(t[3], &p.type_size, &p.type_kind);
        p.name = std::string(t[4]);
      } else if (t.size() == 3) {
        ok = ParseType(t[1], &p.type_size, &p.type_kind);
        p.name = std::string(t[2]);
      }
      if (!ok) return HeaderError(absl::StrCat("bad property line '", line, "'"));
      elements.back().properties.push_back(std::move(p));
    } else {
      return HeaderError(absl::StrCat("unexpected line '", line, "'"));
    }
  }
  if (!have_format) return HeaderError("no format line");

  BodyReader reader(bytes.substr(body_start), format);
  std::vector<float> positions;
  std::vector<int32_t> triangles;
  int64_t num_vertices = 0;
  for (const Element& e : elements) {
    // Every row holds at least one byte (or token) per property: a count beyond that is
    // a corrupt header, refused before anything is allocated for it.
    const int64_t available =
        format == Format::kAscii ? reader.remaining_tokens() : reader.remaining_bytes();
    if (!e.properties.empty() &&
        e.count > available / static_cast<int64_t>(e.properties.size())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "PLY element '", e.name, "' declares ", e.count, " rows; the body is too short"));
    }
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    int xyz[3] = {-1, -1, -1};
    for (size_t i = 0; i < e.properties.size(); ++i) {
      for (int c = 0; c < 3; ++c) {
        if (e.properties[i].name == std::string(1, static_cast<char>('x' + c)) &&
            !e.properties[i].is_list) {
          xyz[c] = static_cast<int>(i);
        }
      }
    }
    if (is_vertex) {
      if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0) {
        return HeaderError("vertex element needs scalar x, y and z properties");
      }
      num_vertices = e.count;
      positions.resize(static_cast<size_t>(e.count) * 3);
    }
    // Rows without properties hold nothing to read, however many the header declares.
    if (e.properties.empty()) continue;
    for (int64_t row = 0; row < e.count; ++row) {
      for (size_t i = 0; i < e.properties.size(); ++i) {
        const Property& p = e.properties[i];
        if (!p.is_list) {
          absl::StatusOr<double> value = reader.Read(p.type_size, p.type_kind);
          if (!value.ok()) return value.status();
          for (int c = 0; c < 3; ++c) {
            if (is_vertex && xyz[c] == static_cast<int>(i)) {
              positions[row * 3 + c] = static_cast<float>(*value);
            }
          }
          continue;
        }
        absl::StatusOr<double> count = reader.Read(p.count_size, p.count_kind);
        if (!count.ok()) return count.status();
        if (*count < 0 || *count > 1024) {
          return absl::InvalidArgumentError(
              absl::StrCat("PLY list of ", *count, " items in element '", e.name, "'"));
        }
        const bool indices =
            is_face && (p.name == "vertex_indices" || p.name == "vertex_index");
        std::vector<int32_t> corners;
        for (int64_t item = 0; item < static_cast<int64_t>(*count); ++item) {
          absl::StatusOr<double> value = reader.Read(p.type_size, p.type_kind);
          if (!value.ok()) return value.status();
          if (!indices) continue;
          if (*value < 0 || *value >= static_cast<double>(num_vertices) ||
              *value != static_cast<double>(static_cast<int64_t>(*value))) {
            return absl::InvalidArgumentError(absl::StrCat(
                "PLY face ", row, " refers to vertex ", *value, " of ", num_vertices));
          }
          corners.push_back(static_cast<int32_t>(*value));
        }
        if (indices && corners.size() < 3) {
          return absl::InvalidArgumentError(
              absl::StrCat("PLY face ", row, " has fewer than 3 corners"));
        }
        for (size_t c = 1; c + 1 < corners.size(); ++c) {
          triangles.insert(triangles.end(), {corners[0], corners[c], corners[c + 1]});
        }
      }
    }
  }
  Mesh mesh;
  mesh.V = Eigen::Map<const Vertices>(positions.data(), num_vertices, 3);
  mesh.F = Eigen::Map<const Faces>(triangles.data(),
                                   static_cast<Eigen::Index>(triangles.size() / 3), 3);
  return mesh;
}

std::string FormatPly(const Mesh& mesh) {
  std::string out = absl::StrCat(
      "ply\nformat binary_little_endian 1.0\nelement vertex ", mesh.num_vertices(),
      "\nproperty float x\nproperty float y\nproperty float z\nelement face ",
      mesh.num_faces(), "\nproperty list uchar int vertex_indices\nend_header\n");
  const size_t header = out.size();
  out.resize(header + static_cast<size_t>(mesh.num_vertices()) * 12 +
             static_cast<size_t>(mesh.num_faces()) * 13);
  char* p = out.data() + header;
  std::memcpy(p, mesh.V.data(), static_cast<size_t>(mesh.num_vertices()) * 12);
  p += mesh.num_vertices() * 12;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    *p++ = 3;
    std::memcpy(p, mesh.F.row(f).data(), 12);
    p += 12;
  }
  return out;
}

}  // namespace posetransfer::pipeline
