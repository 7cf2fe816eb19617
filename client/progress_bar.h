// A one-line progress bar with rate and ETA for long client operations (stderr).
#ifndef POSETRANSFER_CLIENT_PROGRESS_BAR_H_
#define POSETRANSFER_CLIENT_PROGRESS_BAR_H_

#include <chrono>
#include <cstdio>
#include <string>

namespace posetransfer::client {

/// "[#######.............]  7/20 frames  3.5/s  ETA 4s" (`width` characters of bar). The
/// ETA is left out until something is done.
std::string FormatProgress(int done, int total, double elapsed_seconds, int width = 30);

class ProgressBar {
 public:
  /// Draws to `out`; on a terminal the line is redrawn in place, otherwise a line is
  /// printed at most every 10% so logs stay short.
  ProgressBar(int total, std::FILE* out);
  void Update(int done);
  /// Draws the final state and ends the line.
  void Finish();

 private:
  const int total_;
  std::FILE* const out_;
  const bool terminal_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  int done_ = 0;
  int last_decile_ = -1;
  int printed_ = -1;  // `done` of the last line printed
};

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_PROGRESS_BAR_H_
