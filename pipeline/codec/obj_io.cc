#include "pipeline/codec/obj_io.h"

#include <cstdio>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace posetransfer::pipeline {
namespace {

absl::Status LineError(int64_t line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("OBJ line ", line, ": ", what));
}

}  // namespace

absl::StatusOr<Mesh> ParseObj(absl::string_view text) {
  std::vector<float> positions;
  std::vector<int32_t> triangles;
  int64_t line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    line = absl::StripAsciiWhitespace(line);
    if (line.size() < 2 || line[0] == '#') continue;
    std::vector<absl::string_view> tokens =
        absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (tokens[0] == "v") {
      if (tokens.size() < 4) return LineError(line_number, "a vertex needs x y z");
      for (int c = 1; c <= 3; ++c) {
        float value = 0.0f;
        if (!absl::SimpleAtof(tokens[c], &value)) {
          return LineError(line_number, absl::StrCat("bad coordinate '", tokens[c], "'"));
        }
        positions.push_back(value);
      }
    } else if (tokens[0] == "f") {
      if (tokens.size() < 4) return LineError(line_number, "a face needs 3 or more corners");
      const int64_t num_vertices = static_cast<int64_t>(positions.size() / 3);
      std::vector<int32_t> corners;
      for (size_t c = 1; c < tokens.size(); ++c) {
        const absl::string_view index_text = tokens[c].substr(0, tokens[c].find('/'));
        int64_t index = 0;
        if (!absl::SimpleAtoi(index_text, &index) || index == 0) {
          return LineError(line_number, absl::StrCat("bad face index '", tokens[c], "'"));
        }
        index = index > 0 ? index - 1 : num_vertices + index;
        if (index < 0 || index >= num_vertices) {
          return LineError(line_number,
                           absl::StrCat("face index '", tokens[c], "' refers to no vertex"));
        }
        corners.push_back(static_cast<int32_t>(index));
      }
      for (size_t c = 1; c + 1 < corners.size(); ++c) {
        triangles.insert(triangles.end(), {corners[0], corners[c], corners[c + 1]});
      }
    }
  }
  Mesh mesh;
  mesh.V = Eigen::Map<const Vertices>(positions.data(),
                                      static_cast<Eigen::Index>(positions.size() / 3), 3);
  mesh.F = Eigen::Map<const Faces>(triangles.data(),
                                   static_cast<Eigen::Index>(triangles.size() / 3), 3);
  return mesh;
}

std::string FormatObj(const Mesh& mesh) {
  std::string out;
  out.reserve(static_cast<size_t>(mesh.num_vertices()) * 40 +
              static_cast<size_t>(mesh.num_faces()) * 24);
  char line[128];
  for (int64_t i = 0; i < mesh.num_vertices(); ++i) {
    std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g\n", mesh.V(i, 0), mesh.V(i, 1),
                  mesh.V(i, 2));
    out += line;
  }
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    std::snprintf(line, sizeof(line), "f %d %d %d\n", mesh.F(f, 0) + 1, mesh.F(f, 1) + 1,
                  mesh.F(f, 2) + 1);
    out += line;
  }
  return out;
}

}  // namespace posetransfer::pipeline
