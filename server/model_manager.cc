#include "server/model_manager.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace posetransfer::server {
namespace {

// A closed, tall capsule-like sphere (about 200 vertices) for the warm-up transfer.
pipeline::Mesh WarmUpMesh() {
  constexpr int kRings = 12, kSegments = 16;
  pipeline::Mesh m;
  m.V.resize(2 + (kRings - 1) * kSegments, 3);
  m.V.row(0) << 0, 1, 0;
  m.V.row(1) << 0, -1, 0;
  for (int r = 1; r < kRings; ++r) {
    const double theta = M_PI * r / kRings;
    for (int s = 0; s < kSegments; ++s) {
      const double phi = 2 * M_PI * s / kSegments;
      m.V.row(2 + (r - 1) * kSegments + s) << 0.3 * std::sin(theta) * std::cos(phi),
          std::cos(theta), 0.2 * std::sin(theta) * std::sin(phi);
    }
  }
  auto at = [](int r, int s) { return 2 + (r - 1) * kSegments + (s % kSegments); };
  std::vector<Eigen::Vector3i> faces;
  for (int s = 0; s < kSegments; ++s) {
    faces.emplace_back(0, at(1, s + 1), at(1, s));
    faces.emplace_back(1, at(kRings - 1, s), at(kRings - 1, s + 1));
    for (int r = 1; r + 1 < kRings; ++r) {
      faces.emplace_back(at(r, s), at(r, s + 1), at(r + 1, s));
      faces.emplace_back(at(r, s + 1), at(r + 1, s + 1), at(r + 1, s));
    }
  }
  m.F.resize(static_cast<int64_t>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) m.F.row(static_cast<int64_t>(i)) = faces[i].transpose();
  return m;
}

std::string ManifestMetrics(const std::string& manifest_json) {
  const nlohmann::json j = nlohmann::json::parse(manifest_json, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.contains("metrics")) return "{}";
  return j["metrics"].dump();
}

}  // namespace

ModelLoader DefaultModelLoader(const pipeline::RunnerOptions& options) {
  return [options](const std::string& directory)
             -> absl::StatusOr<std::shared_ptr<const pipeline::PoseTransferRunner>> {
    absl::StatusOr<std::unique_ptr<pipeline::PoseTransferRunner>> runner =
        pipeline::PoseTransferRunner::Load(directory, options);
    if (!runner.ok()) return runner.status();
    const pipeline::Mesh mesh = WarmUpMesh();
    const absl::StatusOr<pipeline::RunnerResult> warm = (*runner)->Transfer(mesh, mesh, {});
    if (!warm.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat("warm-up transfer failed: ", warm.status().message()));
    }
    return std::shared_ptr<const pipeline::PoseTransferRunner>(std::move(*runner));
  };
}

absl::StatusOr<std::unique_ptr<ModelManager>> ModelManager::Create(ModelManagerOptions options) {
  if (!options.loader) return absl::InvalidArgumentError("model manager: no loader");
  std::unique_ptr<ModelManager> m(new ModelManager(std::move(options)));
  m->thread_ = std::thread([p = m.get()] { p->Run(); });
  return m;
}

ModelManager::ModelManager(ModelManagerOptions options)
    : options_(std::move(options)), watcher_(RootWatcher::Create(options_.root)) {}

ModelManager::~ModelManager() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  watcher_->Wake();
  if (thread_.joinable()) thread_.join();
}

void ModelManager::Run() {
  while (true) {
    uint64_t generation;
    {
      absl::MutexLock lock(&mu_);
      if (stop_) return;
      generation = poke_generation_;
    }
    if (Step()) continue;
    {
      absl::MutexLock lock(&mu_);
      idle_generation_ = generation;
      if (stop_) return;
    }
    watcher_->Wait(options_.poll_interval);
  }
}

bool ModelManager::Step() {
  const std::map<std::string, std::vector<VersionOnDisk>> disk = ScanModelRoot(options_.root);
  std::string name;
  VersionOnDisk target;
  std::optional<VersionAction> action;
  {
    absl::MutexLock lock(&mu_);
    // Every model on disk is known from the first scan, so that a request for one whose
    // turn to load has not come is told to retry (Unavailable), not that it does not exist.
    for (const auto& [model_name, versions] : disk) models_[model_name];
    for (const auto& [model_name, versions] : disk) {
      Model& model = models_[model_name];
      std::set<int64_t> candidates, loaded;
      for (const VersionOnDisk& v : versions) {
        const auto failed = model.failed_fingerprint.find(v.version);
        if (failed == model.failed_fingerprint.end() || failed->second != v.fingerprint) {
          candidates.insert(v.version);
        }
      }
      for (const auto& [v, handle] : model.loaded) loaded.insert(v);
      action = NextVersionAction(options_.policy, candidates, loaded);
      if (!action) continue;
      name = model_name;
      for (const VersionOnDisk& v : versions) {
        if (v.version == action->version) target = v;
      }
      break;
    }
    if (!action) return false;
    Model& model = models_[name];
    if (action->kind == VersionAction::Kind::kUnload) {
      model.loaded.erase(action->version);  // in-flight requests hold their own handles
      model.versions[action->version].state = VersionState::State::kUnloaded;
      PublishMetricsLocked();
    } else {
      VersionState& state = model.versions[action->version];
      state = VersionState{};
      state.version = action->version;
    }
  }
  if (options_.on_change) options_.on_change();
  if (action->kind == VersionAction::Kind::kUnload) return true;

  // Load without holding the lock: requests keep being served meanwhile.
  absl::StatusOr<std::shared_ptr<const pipeline::PoseTransferRunner>> runner =
      options_.loader(target.directory);
  {
    absl::MutexLock lock(&mu_);
    Model& model = models_[name];
    VersionState& state = model.versions[target.version];
    const bool ok = runner.ok();
    if (ok) {
      state.state = VersionState::State::kAvailable;
      state.tree = (*runner)->tree();
      state.joint_names = (*runner)->joint_names();
      state.metrics_json = ManifestMetrics((*runner)->manifest_json());
      model.loaded[target.version] = ServableHandle{name, target.version, *std::move(runner)};
      model.failed_fingerprint.erase(target.version);
    } else {
      state.state = VersionState::State::kFailed;
      state.reason = std::string(runner.status().message());
      model.failed_fingerprint[target.version] = target.fingerprint;
    }
    if (options_.metrics) {
      options_.metrics->Increment("posetransfer_model_reloads_total",
                                  {{"model", name}, {"result", ok ? "success" : "failure"}});
    }
    PublishMetricsLocked();
  }
  if (options_.on_change) options_.on_change();
  return true;
}

void ModelManager::PublishMetricsLocked() {
  if (!options_.metrics) return;
  for (const auto& [name, model] : models_) {
    options_.metrics->Set("posetransfer_loaded_versions", {{"model", name}},
                          static_cast<double>(model.loaded.size()));
  }
}

std::string ModelManager::ResolveNameLocked(const std::string& name) const {
  if (!name.empty()) return name;
  if (!options_.default_model.empty()) return options_.default_model;
  if (models_.size() == 1) return models_.begin()->first;
  return "";
}

absl::StatusOr<ServableHandle> ModelManager::Get(const std::string& requested,
                                                 int64_t version) const {
  absl::ReaderMutexLock lock(&mu_);
  const std::string name = ResolveNameLocked(requested);
  std::vector<std::string> names;
  for (const auto& [n, m] : models_) names.push_back(n);
  if (name.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "no model named and no default model; choose one of: ", absl::StrJoin(names, ", ")));
  }
  const auto it = models_.find(name);
  if (it == models_.end()) {
    return absl::NotFoundError(absl::StrCat("unknown model '", name, "'; models: ",
                                            names.empty() ? "(none)" : absl::StrJoin(names, ", ")));
  }
  const Model& model = it->second;
  if (model.loaded.empty()) {
    std::string why = "no version has loaded yet";
    if (!model.versions.empty()) {
      const VersionState& last = model.versions.rbegin()->second;
      if (last.state == VersionState::State::kFailed) {
        why = absl::StrCat("version ", last.version, " failed to load: ", last.reason);
      } else if (last.state == VersionState::State::kLoading) {
        why = absl::StrCat("version ", last.version, " is loading");
      }
    }
    return absl::UnavailableError(absl::StrCat("model '", name, "' is not serving: ", why));
  }
  if (version == 0) return model.loaded.rbegin()->second;
  const auto v = model.loaded.find(version);
  if (v == model.loaded.end()) {
    std::vector<int64_t> serving;
    for (const auto& [n, h] : model.loaded) serving.push_back(n);
    return absl::NotFoundError(absl::StrCat("model '", name, "' does not serve version ", version,
                                            " (serving: ", absl::StrJoin(serving, ", "), ")"));
  }
  return v->second;
}

std::vector<ModelState> ModelManager::States() const {
  absl::ReaderMutexLock lock(&mu_);
  std::vector<ModelState> out;
  for (const auto& [name, model] : models_) {
    ModelState s{name, {}};
    for (const auto& [v, state] : model.versions) s.versions.push_back(state);
    out.push_back(std::move(s));
  }
  return out;
}

absl::StatusOr<ModelState> ModelManager::StateOf(const std::string& name) const {
  for (ModelState& s : States()) {
    if (s.name == name) return std::move(s);
  }
  return absl::NotFoundError(absl::StrCat("unknown model '", name, "'"));
}

void ModelManager::Poke() { watcher_->Wake(); }

bool ModelManager::WaitForIdle(absl::Duration timeout) {
  uint64_t wanted;
  {
    absl::MutexLock lock(&mu_);
    wanted = ++poke_generation_;
  }
  watcher_->Wake();
  absl::MutexLock lock(&mu_);
  auto done = [&]() ABSL_SHARED_LOCKS_REQUIRED(mu_) { return idle_generation_ >= wanted || stop_; };
  return mu_.AwaitWithTimeout(absl::Condition(&done), timeout);
}

}  // namespace posetransfer::server
