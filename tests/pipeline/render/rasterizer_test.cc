#include "pipeline/render/rasterizer.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

TEST(Rasterizer, SphereCoversADiskOfTheTile) {
  Image image(200, 100);
  TileView view;
  view.x = 100;
  view.width = view.height = 100;
  RenderMesh(testing::Icosphere(3), view, &image);
  int left = 0, inside = 0, expected_inside = 0;
  for (int y = 0; y < 100; ++y) {
    for (int x = 0; x < 200; ++x) {
      const bool painted = image.rgb[(y * 200 + x) * 3] != 255;
      if (x < 100) {
        left += painted;
        continue;
      }
      // The unit sphere fills 1/1.08 of the tile height: radius ~46 px around (150, 50).
      const double r = std::hypot(x + 0.5 - 150, y + 0.5 - 50);
      if (r < 44) {
        ++expected_inside;
        inside += painted;
      }
      if (r > 48) EXPECT_FALSE(painted) << x << "," << y;
    }
  }
  EXPECT_EQ(left, 0);  // nothing outside the tile
  EXPECT_EQ(inside, expected_inside);
}

TEST(Rasterizer, WritesAPng) {
  Image image(8, 4);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("pt_" + std::to_string(::getpid()) + ".png"))
          .string();
  ASSERT_TRUE(WritePng(image, path).ok());
  std::ifstream in(path, std::ios::binary);
  char magic[8];
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  std::filesystem::remove(path);
  EXPECT_FALSE(WritePng(image, "/nonexistent-dir/x.png").ok());
}

}  // namespace
}  // namespace posetransfer::pipeline
