// posetransfer-meshtool: converts meshes between OBJ, PLY, Draco and glTF, and compares
// two meshes vertex by vertex.
//
//   posetransfer-meshtool convert IN OUT [--method sequential|edgebreaker]
//                                        [--position_bits N] [--up +y|+z|...]
//   posetransfer-meshtool compare A B [--tolerance T]
//   posetransfer-meshtool render OUT.png MESH... [--yaw DEGREES]
//
// Exit codes: 0 ok (compare: within tolerance), 1 compare: the meshes differ, 2 usage,
// 3 unreadable or invalid input, 4 failed output.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/geometry/canonical_frame.h"
#include "pipeline/render/rasterizer.h"

namespace posetransfer::tools {
namespace {

using pipeline::AttributedMesh;

constexpr int kUsage = 2, kInput = 3, kOutput = 4;

int Usage() {
  std::fprintf(stderr,
               "usage:\n"
               "  posetransfer-meshtool convert IN OUT [--method sequential|edgebreaker]\n"
               "                                       [--position_bits N] [--up AXIS]\n"
               "      IN/OUT: .obj, .ply, .drc, .glb or .gltf. --up converts a file whose up\n"
               "      axis is AXIS (+z, -y, ...) to +Y up.\n"
               "  posetransfer-meshtool compare A B [--tolerance T]\n"
               "      the largest distance between vertex i of A and vertex i of B, over A's\n"
               "      bounding-box diagonal; exit 1 when the vertex counts differ or it is\n"
               "      above T (default 1e-6).\n"
               "  posetransfer-meshtool render OUT.png MESH... [--yaw DEGREES]\n"
               "      draws the meshes (+Y up) side by side, each seen from DEGREES about +Y\n"
               "      (default 25; 0 looks at +Z), one scale for all of them.\n");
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

int Compare(const std::vector<std::string>& args) {
  double tolerance = 1e-6;
  if (args.size() != 2 && !(args.size() == 4 && args[2] == "--tolerance" &&
                            absl::SimpleAtod(args[3], &tolerance))) {
    return Usage();
  }
  absl::StatusOr<AttributedMesh> a = pipeline::ReadMeshFile(args[0]);
  absl::StatusOr<AttributedMesh> b = pipeline::ReadMeshFile(args[1]);
  for (const auto* m : {&a, &b}) {
    if (!m->ok()) {
      std::fprintf(stderr, "%s\n", m->status().ToString().c_str());
      return kInput;
    }
  }
  if (a->mesh.num_vertices() != b->mesh.num_vertices()) {
    std::printf("%s has %lld vertices, %s has %lld\n", args[0].c_str(),
                static_cast<long long>(a->mesh.num_vertices()), args[1].c_str(),
                static_cast<long long>(b->mesh.num_vertices()));
    return 1;
  }
  const double diagonal =
      (a->mesh.V.colwise().maxCoeff() - a->mesh.V.colwise().minCoeff()).cast<double>().norm();
  const double largest = (a->mesh.V - b->mesh.V).rowwise().norm().maxCoeff();
  const double relative = largest / std::max(diagonal, 1e-30);
  std::printf("largest vertex distance %.6g (%.3g of the bounding-box diagonal)\n", largest, relative);
  return relative <= tolerance ? 0 : 1;
}

int Render(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  float yaw = 25.0f;
  for (size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--yaw") {
      if (i + 1 >= args.size() || !absl::SimpleAtof(args[i + 1], &yaw)) return Usage();
      ++i;
    } else {
      files.push_back(args[i]);
    }
  }
  if (args.empty() || files.empty()) return Usage();
  std::vector<AttributedMesh> meshes;
  float height = 0.0f;
  for (const std::string& file : files) {
    absl::StatusOr<AttributedMesh> mesh = pipeline::ReadMeshFile(file);
    if (!mesh.ok()) {
      std::fprintf(stderr, "%s\n", mesh.status().ToString().c_str());
      return kInput;
    }
    const Eigen::RowVector3f extent =
        mesh->mesh.V.colwise().maxCoeff() - mesh->mesh.V.colwise().minCoeff();
    height = std::max(height, extent.maxCoeff() * 1.15f);
    meshes.push_back(*std::move(mesh));
  }
  constexpr int kTile = 320;
  pipeline::Image image(kTile * static_cast<int>(meshes.size()), kTile);
  for (size_t i = 0; i < meshes.size(); ++i) {
    pipeline::TileView view;
    view.x = kTile * static_cast<int>(i);
    view.width = view.height = kTile;
    view.yaw_degrees = yaw;
    view.world_height = height;
    pipeline::RenderMesh(meshes[i].mesh, view, &image);
  }
  if (const absl::Status written = pipeline::WritePng(image, args[0]); !written.ok()) {
    std::fprintf(stderr, "%s\n", written.ToString().c_str());
    return kOutput;
  }
  return 0;
}

int Run(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") return Usage();
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "convert") return Convert(rest);
  if (args[0] == "compare") return Compare(rest);
  if (args[0] == "render") return Render(rest);
  return Usage();
}

}  // namespace
}  // namespace posetransfer::tools

int main(int argc, char** argv) {
  return posetransfer::tools::Run(std::vector<std::string>(argv + 1, argv + argc));
}
