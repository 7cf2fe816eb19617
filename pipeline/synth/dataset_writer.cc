#include "pipeline/synth/dataset_writer.h"

#include <atomic>
#include <filesystem>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/common/cpu_count.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/skeleton/standard_trees.h"
#include "pipeline/synth/character.h"
#include "pipeline/synth/pose_mesh.h"
#include "pipeline/synth/poses.h"

namespace posetransfer::pipeline::synth {
namespace {

namespace fs = std::filesystem;

// splitmix64: independent, reproducible seeds from (base seed, stream labels).
uint64_t Mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
uint64_t StreamSeed(uint64_t seed, const std::string& label, uint64_t index) {
  uint64_t h = Mix(seed);
  for (char c : label) h = Mix(h ^ static_cast<uint8_t>(c));
  return Mix(h ^ index);
}

struct Identity {
  std::string id;
  std::string species;
  std::string split;
  const KinematicTree* tree;
  Character character;
};

const RestMesh& AtResolution(const Character& c, const std::string& resolution) {
  return resolution == "train" ? c.train : c.test;
}

Pose MakeAnyPose(const KinematicTree& tree, const std::string& split, uint64_t seed);

// Largest rotation angle (degrees) of any joint but the root: how far from rest a pose is.
double Articulation(const Pose& pose) {
  double most = 0;
  for (size_t j = 1; j < pose.local.size(); ++j) {
    most = std::max(most, Eigen::AngleAxisd(pose.local[j]).angle() * 180.0 / M_PI);
  }
  return most;
}

// Poses for one split: half random within the limits, half clip frames. Test poses are
// at least 25 degrees from rest at some joint, so no test source is in the rest pose.
Pose MakePose(const KinematicTree& tree, const std::string& split, uint64_t seed) {
  for (uint64_t attempt = 0;; ++attempt) {
    Pose pose = MakeAnyPose(tree, split, Mix(seed + attempt));
    if (split != "test" || Articulation(pose) >= 25.0) return pose;
  }
}

Pose MakeAnyPose(const KinematicTree& tree, const std::string& split, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::vector<std::string> clips = ClipNames(tree);
  const bool from_clip = std::uniform_int_distribution<int>(0, 1)(rng) == 1;
  if (from_clip) {
    constexpr int kFrames = 30;
    const std::string& clip = clips[std::uniform_int_distribution<size_t>(0, clips.size() - 1)(rng)];
    const int frame = std::uniform_int_distribution<int>(0, kFrames - 1)(rng);
    // Test frames sit between training frames and use other amplitudes.
    const bool test = split == "test";
    const double amplitude = std::uniform_real_distribution<double>(
        test ? 0.85 : 0.8, test ? 1.15 : 1.1)(rng);
    const double yaw = std::uniform_real_distribution<double>(-180, 180)(rng);
    return ClipPose(tree, clip, frame, kFrames, test ? 0.5 : 0.0, amplitude, yaw);
  }
  Pose p = SamplePose(tree, rng);
  p.name = absl::StrCat("random#", seed % 100000);
  return p;
}

MeshLabels Labels(const Identity& identity, const std::string& resolution, const Pose& pose,
                  const Joints& keypoints) {
  MeshLabels l;
  l.identity = identity.id;
  l.species = identity.species;
  l.tree = identity.tree->name();
  l.resolution = resolution;
  l.pose = pose.name;
  l.keypoints = keypoints;
  l.local_rotations = pose.local;
  return l;
}

absl::Status WritePosed(const std::string& base, const Identity& identity,
                        const std::string& resolution, const Pose& pose,
                        const DracoEncodeOptions& draco) {
  const RestMesh& rest = AtResolution(identity.character, resolution);
  const PosedMesh posed = PoseRestMesh(*identity.tree, identity.character.rest_joints,
                                       rest.mesh.V, rest.weights, pose);
  AttributedMesh mesh;
  mesh.mesh.V = posed.V;
  mesh.mesh.F = rest.mesh.F;
  return WriteMeshRecord(base, mesh, Labels(identity, resolution, pose, posed.joints), draco);
}

nlohmann::json JointsJson(const Joints& J) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index k = 0; k < J.rows(); ++k) out.push_back({J(k, 0), J(k, 1), J(k, 2)});
  return out;
}

}  // namespace

absl::Status DatasetOptions::Validate() const {
  if (train_humanoids < 1 || train_quadrupeds < 1 || test_humanoids < 2 ||
      test_quadrupeds < 2) {
    return absl::InvalidArgumentError(
        "need at least 1 training and 2 test identities of each species");
  }
  if (train_poses < 1 || humanoid_pairs < 0 || quadruped_pairs < 0 ||
      cross_resolution_pairs < 0 || threads < 0) {
    return absl::InvalidArgumentError("pose and pair counts must be positive");
  }
  return absl::OkStatus();
}

absl::Status GenerateDataset(const DatasetOptions& options, const std::string& root,
                             const std::function<void(const std::string&)>& progress) {
  PT_RETURN_IF_ERROR(options.Validate());
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  std::error_code error;
  for (const char* dir : {"identities", "train", "test/humanoid", "test/quadruped",
                          "test/cross_resolution"}) {
    fs::create_directories(fs::path(root) / dir, error);
    if (error) return absl::PermissionDeniedError(absl::StrCat("cannot create ", root, "/", dir));
  }

  // Identities, meshed in parallel.
  std::vector<Identity> identities;
  const std::pair<std::string, const KinematicTree*> species[] = {
      {"humanoid", &Humanoid24Tree()}, {"quadruped", &Quadruped26Tree()}};
  for (const auto& [name, tree] : species) {
    for (const std::string split : {"train", "test"}) {
      const int count = name == "humanoid"
                            ? (split == "train" ? options.train_humanoids : options.test_humanoids)
                            : (split == "train" ? options.train_quadrupeds : options.test_quadrupeds);
      for (int i = 0; i < count; ++i) {
        identities.push_back({absl::StrFormat("%c_%s_%03d", name[0], split, i), name, split, tree, {}});
      }
    }
  }
  const int threads = options.threads > 0 ? options.threads : UsableCpuCount();
  std::atomic<size_t> next{0};
  std::mutex progress_mutex;
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&] {
      for (size_t i = next++; i < identities.size(); i = next++) {
        Identity& id = identities[i];
        id.character = BuildCharacter(*id.tree, id.id, StreamSeed(options.seed, id.id, 0));
        std::lock_guard<std::mutex> lock(progress_mutex);
        say(absl::StrFormat("identity %s: %d + %d vertices, %.2f m%s", id.id,
                            id.character.train.mesh.num_vertices(),
                            id.character.test.mesh.num_vertices(), id.character.height,
                            id.character.traits.empty()
                                ? ""
                                : absl::StrCat(" (", absl::StrJoin(id.character.traits, ", "), ")")));
      }
    });
  }
  for (std::thread& w : workers) w.join();

  const DracoEncodeOptions lossless{.method = DracoMethod::kSequential};
  const DracoEncodeOptions compact{.method = DracoMethod::kEdgebreaker, .position_bits = 16};
  nlohmann::json manifest_identities = nlohmann::json::array();
  for (const Identity& id : identities) {
    const Character& c = id.character;
    for (const std::string resolution : {"train", "test"}) {
      const RestMesh& rest = AtResolution(c, resolution);
      PT_RETURN_IF_ERROR(WriteMeshFile(
          absl::StrCat(root, "/identities/", id.id, "_", resolution, ".drc"),
          {rest.mesh, {{"skin_weights", rest.weights}}}, lossless));
    }
    nlohmann::json j = {{"id", id.id},       {"species", id.species},
                        {"tree", id.tree->name()}, {"split", id.split},
                        {"traits", c.traits}, {"height", c.height},
                        {"train_vertices", c.train.mesh.num_vertices()},
                        {"test_vertices", c.test.mesh.num_vertices()}};
    manifest_identities.push_back(j);
    j["rest_joints"] = JointsJson(c.rest_joints);
    PT_RETURN_IF_ERROR(
        WriteFileAtomically(absl::StrCat(root, "/identities/", id.id, ".json"), j.dump(1)));
  }
  say("wrote identities");

  // Training meshes: training identities, training poses.
  int train_meshes = 0;
  for (const Identity& id : identities) {
    if (id.split != "train") continue;
    fs::create_directories(fs::path(root) / "train" / id.id, error);
    for (int p = 0; p < options.train_poses; ++p) {
      const Pose pose = MakePose(*id.tree, "train", StreamSeed(options.seed, id.id + "/pose", p));
      PT_RETURN_IF_ERROR(WritePosed(absl::StrFormat("%s/train/%s/%04d", root, id.id, p), id,
                                    "train", pose, compact));
      ++train_meshes;
    }
  }
  say(absl::StrCat("wrote ", train_meshes, " training meshes"));

  // Test pair lists.
  std::vector<const Identity*> test_of[2];
  for (const Identity& id : identities) {
    if (id.split == "test") test_of[id.species == "humanoid" ? 0 : 1].push_back(&id);
  }
  struct ListSpec {
    std::string name;
    int count;
  };
  const ListSpec lists[] = {{"humanoid", options.humanoid_pairs},
                            {"quadruped", options.quadruped_pairs},
                            {"cross_resolution", options.cross_resolution_pairs}};
  nlohmann::json counts = {{"train_meshes", train_meshes}};
  for (const ListSpec& list : lists) {
    nlohmann::json pairs = nlohmann::json::array();
    std::mt19937_64 rng(StreamSeed(options.seed, "pairs/" + list.name, 0));
    for (int i = 0; i < list.count; ++i) {
      // Cross-resolution pairs are 60% humanoid and alternate which side is coarse.
      const int s = list.name == "humanoid" ? 0 : list.name == "quadruped" ? 1 : (i % 5 < 3 ? 0 : 1);
      const std::vector<const Identity*>& pool = test_of[s];
      const size_t a = std::uniform_int_distribution<size_t>(0, pool.size() - 1)(rng);
      size_t b = std::uniform_int_distribution<size_t>(0, pool.size() - 2)(rng);
      if (b >= a) ++b;
      const std::string source_res =
          list.name != "cross_resolution" || i % 2 == 0 ? "test" : "train";
      const std::string target_res =
          list.name != "cross_resolution" ? "test" : (i % 2 == 0 ? "train" : "test");
      const KinematicTree& tree = *pool[a]->tree;
      const Pose source_pose = MakePose(tree, "test", StreamSeed(options.seed, list.name + "/src", i));
      const Pose target_pose = MakePose(tree, "test", StreamSeed(options.seed, list.name + "/tgt", i));
      const std::string base = absl::StrFormat("%s/test/%s/%03d", root, list.name, i);
      PT_RETURN_IF_ERROR(WritePosed(base + "_src", *pool[a], source_res, source_pose, lossless));
      PT_RETURN_IF_ERROR(WritePosed(base + "_tgt", *pool[b], target_res, target_pose, lossless));
      PT_RETURN_IF_ERROR(WritePosed(base + "_gt", *pool[a], source_res, target_pose, lossless));
      const std::string rel = absl::StrFormat("test/%s/%03d", list.name, i);
      pairs.push_back({{"source", rel + "_src"},
                       {"target", rel + "_tgt"},
                       {"truth", rel + "_gt"},
                       {"source_identity", pool[a]->id},
                       {"target_identity", pool[b]->id},
                       {"source_resolution", source_res},
                       {"target_resolution", target_res},
                       {"tree", tree.name()}});
    }
    PT_RETURN_IF_ERROR(WriteFileAtomically(absl::StrCat(root, "/test/", list.name, ".json"),
                                           nlohmann::json{{"name", list.name}, {"pairs", pairs}}.dump(1)));
    counts[list.name + "_pairs"] = list.count;
    say(absl::StrCat("wrote ", list.count, " ", list.name, " test pairs"));
  }

  nlohmann::json manifest = {{"format_version", 1},
                             {"seed", options.seed},
                             {"identities", manifest_identities},
                             {"counts", counts},
                             {"units", "metres, +Y up, facing +Z"}};
  return WriteFileAtomically(absl::StrCat(root, "/dataset.json"), manifest.dump(1));
}

}  // namespace posetransfer::pipeline::synth
