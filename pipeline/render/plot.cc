#include "pipeline/render/plot.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "pipeline/render/rasterizer.h"

namespace posetransfer::pipeline {
namespace {

void Put(Image* image, int x, int y, const uint8_t rgb[3]) {
  if (x < 0 || y < 0 || x >= image->width || y >= image->height) return;
  std::copy(rgb, rgb + 3, &image->rgb[(static_cast<size_t>(y) * image->width + x) * 3]);
}

void Line(Image* image, double x0, double y0, double x1, double y1, const uint8_t rgb[3]) {
  const int n = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    Put(image, static_cast<int>(std::lround(x0 + t * (x1 - x0))),
        static_cast<int>(std::lround(y0 + t * (y1 - y0))), rgb);
  }
}

}  // namespace

absl::Status WriteLossCurvePng(const std::string& path, const std::vector<double>& x,
                               const std::vector<std::vector<double>>& series,
                               const std::vector<std::string>& names) {
  constexpr int kW = 800, kH = 400, kMargin = 20;
  Image image(kW, kH);
  double lo = 1e300, hi = -1e300;
  for (const auto& s : series) {
    for (double v : s) {
      if (v > 0) {
        lo = std::min(lo, std::log10(v));
        hi = std::max(hi, std::log10(v));
      }
    }
  }
  if (x.empty() || lo > hi) return absl::InvalidArgumentError("nothing to plot");
  lo = std::floor(lo);
  hi = std::ceil(hi + 1e-9);
  const double x0 = x.front(), x1 = std::max(x.back(), x.front() + 1);
  auto px = [&](double v) { return kMargin + (v - x0) / (x1 - x0) * (kW - 2 * kMargin); };
  auto py = [&](double v) { return kH - kMargin - (v - lo) / (hi - lo) * (kH - 2 * kMargin); };
  const uint8_t grid[3] = {225, 225, 225}, axis[3] = {120, 120, 120};
  for (double d = lo; d <= hi; d += 1) Line(&image, kMargin, py(d), kW - kMargin, py(d), grid);
  Line(&image, kMargin, kMargin, kMargin, kH - kMargin, axis);
  Line(&image, kMargin, kH - kMargin, kW - kMargin, kH - kMargin, axis);
  const uint8_t colors[6][3] = {{0, 0, 0},   {30, 90, 220}, {20, 160, 60},
                                {210, 40, 40}, {240, 140, 0}, {140, 50, 170}};
  for (size_t s = 0; s < series.size(); ++s) {
    for (size_t i = 1; i < series[s].size() && i < x.size(); ++i) {
      if (series[s][i - 1] <= 0 || series[s][i] <= 0) continue;
      Line(&image, px(x[i - 1]), py(std::log10(series[s][i - 1])), px(x[i]),
           py(std::log10(series[s][i])), colors[s % 6]);
    }
  }
  std::ofstream legend(path + ".txt");
  static const char* kColorNames[] = {"black", "blue", "green", "red", "orange", "purple"};
  legend << "log10 axis from 1e" << lo << " to 1e" << hi << "; x from " << x0 << " to " << x1
         << "\n";
  for (size_t s = 0; s < names.size(); ++s) legend << kColorNames[s % 6] << ": " << names[s] << "\n";
  return WritePng(image, path);
}

}  // namespace posetransfer::pipeline
