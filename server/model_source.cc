#include "server/model_source.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace posetransfer::server {
namespace {

namespace fs = std::filesystem;

std::string Fingerprint(const fs::path& manifest) {
  std::error_code error;
  const auto size = fs::file_size(manifest, error);
  if (error) return "";
  const auto time = fs::last_write_time(manifest, error);
  if (error) return "";
  return absl::StrCat(size, "@", time.time_since_epoch().count());
}

}  // namespace

std::map<std::string, std::vector<VersionOnDisk>> ScanModelRoot(const std::string& root) {
  std::map<std::string, std::vector<VersionOnDisk>> out;
  std::error_code error;
  for (fs::directory_iterator it(root, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.' || !it->is_directory(error)) continue;
    std::vector<VersionOnDisk>& versions = out[name];
    std::error_code inner;
    for (fs::directory_iterator v(it->path(), inner), vend; !inner && v != vend; v.increment(inner)) {
      int64_t number = 0;
      if (!v->is_directory(inner) || !absl::SimpleAtoi(v->path().filename().string(), &number) ||
          number < 1 || v->path().filename().string()[0] == '+') {
        continue;
      }
      versions.push_back({number, v->path().string(), Fingerprint(v->path() / "manifest.json")});
    }
    std::sort(versions.begin(), versions.end(),
              [](const VersionOnDisk& a, const VersionOnDisk& b) { return a.version < b.version; });
  }
  return out;
}

std::unique_ptr<RootWatcher> RootWatcher::Create(const std::string& root) {
  std::unique_ptr<RootWatcher> w(new RootWatcher(root));
  w->AddWatches();
  return w;
}

RootWatcher::RootWatcher(std::string root)
    : root_(std::move(root)),
      inotify_fd_(inotify_init1(IN_NONBLOCK | IN_CLOEXEC)),
      wake_fd_(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {}

RootWatcher::~RootWatcher() {
  if (inotify_fd_ >= 0) close(inotify_fd_);
  if (wake_fd_ >= 0) close(wake_fd_);
}

void RootWatcher::AddWatches() {
  if (inotify_fd_ < 0) return;
  constexpr uint32_t kMask = IN_CREATE | IN_DELETE | IN_MOVED_TO | IN_MOVED_FROM |
                             IN_CLOSE_WRITE | IN_DELETE_SELF | IN_MOVE_SELF;
  std::vector<std::string> folders = {root_};
  std::error_code error;
  for (fs::directory_iterator it(root_, error), end; !error && it != end; it.increment(error)) {
    if (it->is_directory(error)) folders.push_back(it->path().string());
  }
  for (const std::string& folder : folders) {
    // Re-adding an existing watch just returns its descriptor.
    const int wd = inotify_add_watch(inotify_fd_, folder.c_str(), kMask);
    if (wd >= 0) watches_[folder] = wd;
  }
}

void RootWatcher::Wait(absl::Duration timeout) {
  pollfd fds[2] = {{inotify_fd_, POLLIN, 0}, {wake_fd_, POLLIN, 0}};
  const int ms = static_cast<int>(std::max<int64_t>(0, absl::ToInt64Milliseconds(timeout)));
  if (poll(fds, 2, ms) > 0) {
    char buffer[4096];
    // Drain both; the caller rescans everything anyway.
    while (inotify_fd_ >= 0 && read(inotify_fd_, buffer, sizeof(buffer)) > 0) {
    }
    uint64_t count;
    while (wake_fd_ >= 0 && read(wake_fd_, &count, sizeof(count)) > 0) {
    }
  }
  AddWatches();  // new model folders get watched too
}

void RootWatcher::Wake() {
  const uint64_t one = 1;
  if (wake_fd_ >= 0) (void)!write(wake_fd_, &one, sizeof(one));
}

}  // namespace posetransfer::server
