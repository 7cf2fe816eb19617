// A fixed pool of worker threads behind a bounded queue: the server's admission
// control. A full queue refuses work at once (RESOURCE_EXHAUSTED upstream) instead of
// letting latency grow without bound.
#ifndef POSETRANSFER_SERVER_WORK_QUEUE_H_
#define POSETRANSFER_SERVER_WORK_QUEUE_H_

#include <deque>
#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace posetransfer::server {

class WorkQueue {
 public:
  /// `threads` >= 1 workers; at most `depth` tasks wait beyond the running ones.
  WorkQueue(int threads, int depth);
  /// Runs what is queued, then joins the workers.
  ~WorkQueue();
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  /// Queues `task`; false (and `task` dropped) when the queue is full.
  bool TrySubmit(std::function<void()> task);
  /// Tasks queued or running.
  int pending() const;

 private:
  void Work();
  const int depth_;
  mutable absl::Mutex mu_;
  std::deque<std::function<void()>> queue_ ABSL_GUARDED_BY(mu_);
  int running_ ABSL_GUARDED_BY(mu_) = 0;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::thread> workers_;
};

}  // namespace posetransfer::server

#endif  // POSETRANSFER_SERVER_WORK_QUEUE_H_
