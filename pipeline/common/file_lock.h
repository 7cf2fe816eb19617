// An exclusive advisory lock on a file (flock), held for the lifetime of the object, so
// that two processes do not share one working directory by mistake.
#ifndef POSETRANSFER_PIPELINE_COMMON_FILE_LOCK_H_
#define POSETRANSFER_PIPELINE_COMMON_FILE_LOCK_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace posetransfer::pipeline {

class FileLock {
 public:
  /// Creates `path` if needed and locks it without waiting. FailedPrecondition when
  /// another open file description (this process or another) holds the lock,
  /// PermissionDenied when the file cannot be opened; both name the path.
  static absl::StatusOr<std::unique_ptr<FileLock>> Acquire(const std::string& path);

  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();  // releases the lock (the file stays)

 private:
  explicit FileLock(int fd) : fd_(fd) {}
  int fd_;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_COMMON_FILE_LOCK_H_
