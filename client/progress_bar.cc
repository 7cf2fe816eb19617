#include "client/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace posetransfer::client {

std::string FormatProgress(int done, int total, double elapsed_seconds, int width) {
  const double fraction = total > 0 ? std::clamp(static_cast<double>(done) / total, 0.0, 1.0) : 1.0;
  const int filled = static_cast<int>(std::lround(fraction * width));
  std::string line = absl::StrFormat("[%s%s] %d/%d frames", std::string(filled, '#'),
                                     std::string(width - filled, '.'), done, total);
  if (done > 0 && elapsed_seconds > 0) {
    const double rate = done / elapsed_seconds;
    absl::StrAppendFormat(&line, "  %.1f/s", rate);
    if (done < total) absl::StrAppendFormat(&line, "  ETA %.0fs", (total - done) / rate);
  }
  return line;
}

ProgressBar::ProgressBar(int total, std::FILE* out)
    : total_(total), out_(out), terminal_(isatty(fileno(out)) == 1) {}

void ProgressBar::Update(int done) {
  done_ = done;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (terminal_) {
    std::fprintf(out_, "\r%s ", FormatProgress(done, total_, elapsed).c_str());
    std::fflush(out_);
    return;
  }
  const int decile = total_ > 0 ? 10 * done / total_ : 10;
  if (decile != last_decile_) {
    last_decile_ = decile;
    printed_ = done;
    std::fprintf(out_, "%s\n", FormatProgress(done, total_, elapsed).c_str());
  }
}

void ProgressBar::Finish() {
  if (terminal_) {
    Update(done_);
    std::fprintf(out_, "\n");
  } else if (printed_ != done_) {
    last_decile_ = -1;
    Update(done_);
  }
}

}  // namespace posetransfer::client
