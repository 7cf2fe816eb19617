#include "server/work_queue.h"

#include <algorithm>

namespace posetransfer::server {

WorkQueue::WorkQueue(int threads, int depth) : depth_(std::max(0, depth)) {
  for (int i = 0; i < std::max(1, threads); ++i) workers_.emplace_back([this] { Work(); });
}

WorkQueue::~WorkQueue() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  for (std::thread& t : workers_) t.join();
}

bool WorkQueue::TrySubmit(std::function<void()> task) {
  absl::MutexLock lock(&mu_);
  // A task may start at once when a worker is free; otherwise it waits in the queue.
  const int free_workers = static_cast<int>(workers_.size()) - running_;
  if (stop_ || static_cast<int>(queue_.size()) >= depth_ + std::max(0, free_workers)) return false;
  queue_.push_back(std::move(task));
  return true;
}

int WorkQueue::pending() const {
  absl::MutexLock lock(&mu_);
  return static_cast<int>(queue_.size()) + running_;
}

void WorkQueue::Work() {
  while (true) {
    std::function<void()> task;
    {
      absl::MutexLock lock(&mu_);
      mu_.Await(absl::Condition(
          +[](WorkQueue* q) ABSL_EXCLUSIVE_LOCKS_REQUIRED(q->mu_) { return q->stop_ || !q->queue_.empty(); },
          this));
      if (queue_.empty()) return;  // stopping and drained
      task = std::move(queue_.front());
      queue_.pop_front();
      ++running_;
    }
    task();
    absl::MutexLock lock(&mu_);
    --running_;
  }
}

}  // namespace posetransfer::server
