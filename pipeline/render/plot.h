// Line plots for training curves, drawn with the project's own image and PNG code.
#ifndef POSETRANSFER_PIPELINE_RENDER_PLOT_H_
#define POSETRANSFER_PIPELINE_RENDER_PLOT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace posetransfer::pipeline {

/// Plots each series (log10 of its values, non-positive values skipped) against `x` in a
/// 800 x 400 PNG. Colours in order: black, blue, green, red, orange, purple; faint grid
/// lines mark each power of ten. `names` are written to a sidecar PATH.txt legend.
absl::Status WriteLossCurvePng(const std::string& path, const std::vector<double>& x,
                               const std::vector<std::vector<double>>& series,
                               const std::vector<std::string>& names);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_RENDER_PLOT_H_
