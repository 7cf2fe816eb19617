// posetransfer-synth: writes the procedural data set (see
// pipeline/synth/dataset_writer.h for the layout) and a PNG contact sheet of it.
//
//   posetransfer-synth --out data/synth [--preset default|small] [--seed N] [--threads N]
//                      [--contact_sheet data/synth/contact_sheet.png]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include <ATen/Parallel.h>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/render/rasterizer.h"
#include "pipeline/synth/dataset_writer.h"

ABSL_FLAG(std::string, out, "", "Output folder of the data set (required).");
ABSL_FLAG(std::string, preset, "default",
          "default: 132 humanoid and 72 quadruped identities (12 and 8 of them for tests), 400 "
          "test pairs; small: a few of "
          "each, for tests.");
ABSL_FLAG(int, train_humanoids, 0,
          "Training humanoid identities instead of the preset's (0 = the preset's). Test "
          "identities and pairs do not depend on it.");
ABSL_FLAG(int, train_quadrupeds, 0, "Training quadruped identities, as --train_humanoids.");
ABSL_FLAG(uint64_t, seed, 20261213, "Seed of everything generated.");
ABSL_FLAG(int, threads, 0, "Meshing threads; 0 = the CPUs this process may use.");
ABSL_FLAG(std::string, contact_sheet, "",
          "PNG to write with sample identities and poses (default OUT/contact_sheet.png).");

namespace posetransfer::tools {
namespace {

using pipeline::Image;
using pipeline::TileView;

// Rows: humanoid identities at rest, humanoid training poses, quadrupeds likewise.
absl::Status WriteContactSheet(const std::string& root, const std::string& path) {
  constexpr int kTile = 200, kColumns = 8;
  Image image(kTile * kColumns, kTile * 4);
  const Eigen::Vector3f colors[] = {{0.55f, 0.65f, 0.85f}, {0.85f, 0.6f, 0.5f}};
  for (int row = 0; row < 4; ++row) {
    const char species = row < 2 ? 'h' : 'q';
    for (int col = 0; col < kColumns; ++col) {
      std::string file;
      if (row % 2 == 0) {
        file = absl::StrFormat("%s/identities/%c_train_%03d_test.drc", root, species, col);
      } else {
        file = absl::StrFormat("%s/train/%c_train_%03d/%04d.drc", root, species, col % 4, col);
      }
      if (!std::filesystem::exists(file)) continue;
      absl::StatusOr<pipeline::AttributedMesh> mesh = pipeline::ReadMeshFile(file);
      if (!mesh.ok()) return mesh.status();
      TileView view;
      view.x = col * kTile;
      view.y = row * kTile;
      view.width = view.height = kTile;
      view.yaw_degrees = species == 'h' ? 25.0f : 60.0f;
      view.color = colors[species == 'h' ? 0 : 1];
      pipeline::RenderMesh(mesh->mesh, view, &image);
    }
  }
  return pipeline::WritePng(image, path);
}

int Run() {
  const std::string out = absl::GetFlag(FLAGS_out);
  if (out.empty()) {
    std::fprintf(stderr, "--out is required\n%s\n", absl::ProgramUsageMessage().data());
    return 2;
  }
  pipeline::synth::DatasetOptions options;
  options.seed = absl::GetFlag(FLAGS_seed);
  options.threads = absl::GetFlag(FLAGS_threads);
  if (absl::GetFlag(FLAGS_preset) == "small") {
    options.train_humanoids = options.train_quadrupeds = 2;
    options.test_humanoids = options.test_quadrupeds = 2;
    options.train_poses = 3;
    options.humanoid_pairs = options.quadruped_pairs = options.cross_resolution_pairs = 4;
  } else if (absl::GetFlag(FLAGS_preset) != "default") {
    std::fprintf(stderr, "unknown --preset %s (default, small)\n",
                 absl::GetFlag(FLAGS_preset).c_str());
    return 2;
  }
  if (absl::GetFlag(FLAGS_train_humanoids) > 0)
    options.train_humanoids = absl::GetFlag(FLAGS_train_humanoids);
  if (absl::GetFlag(FLAGS_train_quadrupeds) > 0)
    options.train_quadrupeds = absl::GetFlag(FLAGS_train_quadrupeds);
  at::set_num_threads(1);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const absl::Status status =
      pipeline::synth::GenerateDataset(options, out, [&](const std::string& line) {
        std::printf("[%6.1fs] %s\n", elapsed(), line.c_str());
        std::fflush(stdout);
      });
  if (!status.ok()) {
    std::fprintf(stderr, "posetransfer-synth: %s\n", status.ToString().c_str());
    return 1;
  }
  std::string sheet = absl::GetFlag(FLAGS_contact_sheet);
  if (sheet.empty()) sheet = out + "/contact_sheet.png";
  if (const absl::Status s = WriteContactSheet(out, sheet); !s.ok()) {
    std::fprintf(stderr, "posetransfer-synth: contact sheet: %s\n", s.ToString().c_str());
    return 1;
  }
  uintmax_t bytes = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(out)) {
    if (entry.is_regular_file()) bytes += entry.file_size();
  }
  std::printf("posetransfer-synth: wrote %s (%.1f MB) in %.1f s; contact sheet %s\n",
              out.c_str(), bytes / 1e6, elapsed(), sheet.c_str());
  return 0;
}

}  // namespace
}  // namespace posetransfer::tools

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage("Writes the procedural pose-transfer data set.");
  absl::ParseCommandLine(argc, argv);
  return posetransfer::tools::Run();
}
