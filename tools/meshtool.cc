// posetransfer-meshtool: converts meshes between OBJ, PLY and Draco.
//
//   posetransfer-meshtool convert IN OUT [--method sequential|edgebreaker]
//                                        [--position_bits N] [--up +y|+z|...]
//
// Exit codes: 0 ok, 2 usage, 3 unreadable or invalid input, 4 failed output.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/geometry/canonical_frame.h"

namespace posetransfer::tools {
namespace {

using pipeline::AttributedMesh;

constexpr int kUsage = 2, kInput = 3, kOutput = 4;

int Usage() {
  std::fprintf(stderr,
               "usage:\n"
               "  posetransfer-meshtool convert IN OUT [--method sequential|edgebreaker]\n"
               "                                       [--position_bits N] [--up AXIS]\n"
               "      IN/OUT: .obj, .ply or .drc. --up converts a file whose up axis is\n"
               "      AXIS (+z, -y, ...) to +Y up.\n");
  return kUsage;
}

int Convert(const std::vector<std::string>& args) {
  if (args.size() < 2) return Usage();
  pipeline::DracoEncodeOptions draco;
  pipeline::UpAxis up = pipeline::UpAxis::kPlusY;
  for (size_t i = 2; i < args.size(); i += 2) {
    if (i + 1 >= args.size()) return Usage();
    const std::string& flag = args[i];
    const std::string& value = args[i + 1];
    if (flag == "--method" && (value == "sequential" || value == "edgebreaker")) {
      draco.method = value == "sequential" ? pipeline::DracoMethod::kSequential
                                           : pipeline::DracoMethod::kEdgebreaker;
    } else if (flag == "--position_bits" && absl::SimpleAtoi(value, &draco.position_bits)) {
    } else if (flag == "--up") {
      auto parsed = pipeline::ParseUpAxis(value);
      if (!parsed.ok()) {
        std::fprintf(stderr, "%s\n", std::string(parsed.status().message()).c_str());
        return kUsage;
      }
      up = *parsed;
    } else {
      std::fprintf(stderr, "bad option %s %s\n", flag.c_str(), value.c_str());
      return Usage();
    }
  }
  absl::StatusOr<AttributedMesh> mesh = pipeline::ReadMeshFile(args[0]);
  if (!mesh.ok()) {
    std::fprintf(stderr, "%s\n", mesh.status().ToString().c_str());
    return kInput;
  }
  mesh->mesh.V = (mesh->mesh.V.cast<double>() *
                  pipeline::UpAxisToYUp(up).transpose()).cast<float>();
  if (const absl::Status written = pipeline::WriteMeshFile(args[1], *mesh, draco);
      !written.ok()) {
    std::fprintf(stderr, "%s\n", written.ToString().c_str());
    return kOutput;
  }
  std::printf("%s -> %s: %lld vertices, %lld faces, %llu bytes\n", args[0].c_str(),
              args[1].c_str(), static_cast<long long>(mesh->mesh.num_vertices()),
              static_cast<long long>(mesh->mesh.num_faces()),
              static_cast<unsigned long long>(std::filesystem::file_size(args[1])));
  return 0;
}

int Run(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") return Usage();
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "convert") return Convert(rest);
  return Usage();
}

}  // namespace
}  // namespace posetransfer::tools

int main(int argc, char** argv) {
  return posetransfer::tools::Run(std::vector<std::string>(argv + 1, argv + argc));
}
