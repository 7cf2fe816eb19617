// posetransfer-zeroad: pose-transfer data from skinned 0 A.D. characters that share one
// skeleton and its animations (Debian's 0ad-data; scripts/zero-ad-data.sh fetches it and
// runs this).
//
//   posetransfer-zeroad triplets --characters FILE --animations DIR[,DIR...] --out DIR
//                                [--count 30] [--seed 1] [--scale 0.42]
//     a folder of triplets with exact truth, in the layout `posetransfer-eval --triplets`
//     scores: NN_src.obj (the source, keeps its identity), NN_tgt.obj (another character,
//     gives its pose), NN_gt.obj (the source's vertices in the target's pose) and
//     triplets.tsv (which character, clip and frame each one is). Source and target take
//     frames of two different clips and are two different characters.
//   posetransfer-zeroad train --characters FILE --animations DIR[,DIR...] --out ROOT
//                             [--poses 24] [--seed 1] [--scale 0.42]
//     training identities for posetransfer-train --extra_data ROOT: ROOT/train/z_NAME/
//     NNNN.drc + .json (pipeline/data/mesh_record.h), each pose a frame of a clip, with
//     the humanoid-24 keypoints of a 0 A.D. biped (pipeline/data/zero_ad_biped.h).
//
// FILE: one character per line, "NAME BODY.pmd [POINT=PROP.pmd ...]" (paths relative to
// FILE's folder; '#' starts a comment). Every *.psa under the DIRs with the characters'
// bone count is a clip; draws use `--seed`. Exit codes: 0 ok, 2 usage, 3 unreadable or
// invalid input, 4 failed output.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "pipeline/codec/mesh_file.h"
#include "pipeline/codec/obj_io.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/data/zero_ad_biped.h"
#include "pipeline/data/zero_ad_character.h"

ABSL_FLAG(std::string, characters, "", "Characters file (required; see the top of this file).");
ABSL_FLAG(std::string, animations, "",
          "Folders searched for *.psa clips, comma-separated (required).");
ABSL_FLAG(std::string, out, "", "Output folder (required).");
ABSL_FLAG(int, count, 30, "triplets: triplets to write.");
ABSL_FLAG(int, poses, 24, "train: poses per character.");
ABSL_FLAG(uint64_t, seed, 1, "Seed of the draw of characters, clips and frames.");
ABSL_FLAG(double, scale, 0.42,
          "Factor on every position (0.42: 0 A.D.'s biped, about 4 units tall with a head, "
          "stands about 1.7).");

namespace posetransfer::tools {
namespace {

namespace fs = std::filesystem;
using pipeline::BoneState;
using pipeline::ZeroAdAnimation;
using pipeline::ZeroAdCharacter;
using pipeline::ZeroAdModel;

constexpr int kUsage = 2, kInput = 3, kOutput = 4;
constexpr int64_t kMaxFileBytes = int64_t{256} << 20;

struct NamedCharacter {
  std::string name;
  ZeroAdCharacter character;
};

struct Clip {
  std::string name;  // path relative to the parent of the folder it was found in
  ZeroAdAnimation animation;
};

// `status` with `where` in front of its message.
absl::Status At(absl::string_view where, const absl::Status& status) {
  return absl::Status(status.code(), absl::StrCat(where, ": ", status.message()));
}

absl::StatusOr<ZeroAdModel> ReadModel(const fs::path& path) {
  PT_ASSIGN_OR_RETURN(const std::string bytes, pipeline::ReadFileBytes(path.string(), kMaxFileBytes));
  absl::StatusOr<ZeroAdModel> model = pipeline::ParseZeroAdModel(bytes);
  if (!model.ok()) return At(path.string(), model.status());
  return model;
}

absl::StatusOr<std::vector<NamedCharacter>> ReadCharacters(const fs::path& file) {
  PT_ASSIGN_OR_RETURN(const std::string text, pipeline::ReadFileBytes(file.string(), kMaxFileBytes));
  const fs::path base = file.parent_path();
  std::vector<NamedCharacter> characters;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    line = absl::StripAsciiWhitespace(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    const std::vector<std::string> fields =
        absl::StrSplit(line, absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (fields.size() < 2) {
      return absl::InvalidArgumentError(
          absl::StrCat(file.string(), ":", line_number, ": expected NAME BODY.pmd [POINT=PROP.pmd ...]"));
    }
    PT_ASSIGN_OR_RETURN(ZeroAdModel body, ReadModel(base / fields[1]));
    std::vector<std::pair<std::string, ZeroAdModel>> props;
    for (size_t i = 2; i < fields.size(); ++i) {
      const size_t eq = fields[i].find('=');
      if (eq == std::string::npos || eq == 0) {
        return absl::InvalidArgumentError(
            absl::StrCat(file.string(), ":", line_number, ": expected POINT=PROP.pmd, got ", fields[i]));
      }
      PT_ASSIGN_OR_RETURN(ZeroAdModel prop, ReadModel(base / fields[i].substr(eq + 1)));
      props.emplace_back(fields[i].substr(0, eq), std::move(prop));
    }
    absl::StatusOr<ZeroAdCharacter> character = ZeroAdCharacter::Make(std::move(body), std::move(props));
    if (!character.ok()) return At(absl::StrCat(file.string(), ":", line_number), character.status());
    characters.push_back({fields[0], *std::move(character)});
  }
  if (characters.size() < 2) {
    return absl::InvalidArgumentError(absl::StrCat(file.string(), " names fewer than 2 characters"));
  }
  for (const NamedCharacter& c : characters) {
    if (c.character.num_bones() != characters[0].character.num_bones()) {
      return absl::InvalidArgumentError(absl::StrCat(
          c.name, " has ", c.character.num_bones(), " bones, ", characters[0].name, " ",
          characters[0].character.num_bones(), ": the characters must share a skeleton"));
    }
  }
  return characters;
}

// Every *.psa under the comma-separated folders `dirs` (each folder's sorted by path, in
// the order given) with `num_bones` bones; the others are counted in `skipped`. A clip's
// name is its path relative to its folder's parent.
absl::StatusOr<std::vector<Clip>> ReadClips(const std::string& dirs, int num_bones, int* skipped) {
  std::vector<Clip> clips;
  *skipped = 0;
  for (absl::string_view dir_name : absl::StrSplit(dirs, ',', absl::SkipEmpty())) {
    const fs::path dir{std::string(dir_name)};
    std::error_code error;
    std::vector<fs::path> paths;
    for (fs::recursive_directory_iterator it(dir, error), end; !error && it != end;
         it.increment(error)) {
      if (it->is_regular_file() && it->path().extension() == ".psa") paths.push_back(it->path());
    }
    if (error) return absl::NotFoundError(absl::StrCat("cannot list ", dir.string(), ": ", error.message()));
    std::sort(paths.begin(), paths.end());
    for (const fs::path& path : paths) {
      PT_ASSIGN_OR_RETURN(const std::string bytes, pipeline::ReadFileBytes(path.string(), kMaxFileBytes));
      absl::StatusOr<ZeroAdAnimation> animation = pipeline::ParseZeroAdAnimation(bytes);
      if (!animation.ok()) return At(path.string(), animation.status());
      if (animation->num_bones != num_bones) {
        ++*skipped;
        continue;
      }
      clips.push_back({fs::relative(path, dir.parent_path()).string(), *std::move(animation)});
    }
  }
  if (clips.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(dirs, " holds fewer than 2 clips of ", num_bones, " bones"));
  }
  return clips;
}

// Draws with the generator's raw output (not std distributions), the same everywhere.
class Draw {
 public:
  explicit Draw(uint64_t seed) : rng_(seed) {}
  size_t operator()(size_t n) { return static_cast<size_t>(rng_() % n); }
  // An index in [0, n) other than `other`.
  size_t Other(size_t other, size_t n) { return (other + 1 + (*this)(n - 1)) % n; }

 private:
  std::mt19937_64 rng_;
};

struct Inputs {
  std::vector<NamedCharacter> characters;
  std::vector<Clip> clips;
};

absl::StatusOr<Inputs> ReadInputs() {
  Inputs inputs;
  PT_ASSIGN_OR_RETURN(inputs.characters, ReadCharacters(absl::GetFlag(FLAGS_characters)));
  int skipped = 0;
  PT_ASSIGN_OR_RETURN(inputs.clips, ReadClips(absl::GetFlag(FLAGS_animations),
                                              inputs.characters[0].character.num_bones(), &skipped));
  int fewest = 1 << 30, most = 0;
  for (const NamedCharacter& c : inputs.characters) {
    fewest = std::min(fewest, c.character.num_vertices());
    most = std::max(most, c.character.num_vertices());
  }
  std::printf("%zu characters (%d-%d vertices), %zu clips (%d of another skeleton skipped)\n",
              inputs.characters.size(), fewest, most, inputs.clips.size(), skipped);
  return inputs;
}

absl::Status WriteTriplets(const Inputs& in, const fs::path& out, int count, float scale) {
  Draw draw(absl::GetFlag(FLAGS_seed));
  std::string table = "id\tsource\tsource_clip\tsource_frame\ttarget\ttarget_clip\ttarget_frame\n";
  for (int i = 0; i < count; ++i) {
    const size_t s = draw(in.characters.size());
    const size_t t = draw.Other(s, in.characters.size());
    const size_t source_clip = draw(in.clips.size());
    const size_t target_clip = draw.Other(source_clip, in.clips.size());
    const size_t source_frame = draw(in.clips[source_clip].animation.frames.size());
    const size_t target_frame = draw(in.clips[target_clip].animation.frames.size());
    const auto& source_pose = in.clips[source_clip].animation.frames[source_frame];
    const auto& target_pose = in.clips[target_clip].animation.frames[target_frame];
    const std::string id = absl::StrFormat("%02d", i);
    const std::tuple<const char*, const ZeroAdCharacter*, const std::vector<BoneState>*> meshes[] = {
        {"src", &in.characters[s].character, &source_pose},
        {"tgt", &in.characters[t].character, &target_pose},
        {"gt", &in.characters[s].character, &target_pose}};
    for (const auto& [suffix, character, pose] : meshes) {
      PT_ASSIGN_OR_RETURN(const pipeline::Mesh mesh, character->Posed(*pose, scale));
      PT_RETURN_IF_ERROR(mesh.Validate());
      PT_RETURN_IF_ERROR(pipeline::WriteFileAtomically(
          (out / absl::StrCat(id, "_", suffix, ".obj")).string(), pipeline::FormatObj(mesh)));
    }
    absl::StrAppend(&table, id, "\t", in.characters[s].name, "\t", in.clips[source_clip].name,
                    "\t", source_frame, "\t", in.characters[t].name, "\t",
                    in.clips[target_clip].name, "\t", target_frame, "\n");
  }
  PT_RETURN_IF_ERROR(pipeline::WriteFileAtomically((out / "triplets.tsv").string(), table));
  std::printf("%d triplets -> %s\n", count, out.c_str());
  return absl::OkStatus();
}

absl::Status WriteTraining(const Inputs& in, const fs::path& root, int poses, float scale) {
  Draw draw(absl::GetFlag(FLAGS_seed));
  const pipeline::DracoEncodeOptions draco{.method = pipeline::DracoMethod::kSequential};
  for (const NamedCharacter& c : in.characters) {
    PT_ASSIGN_OR_RETURN(const pipeline::ZeroAdBipedKeypoints rig,
                        pipeline::ZeroAdBipedKeypoints::Make(c.character.body()));
    const fs::path dir = root / "train" / absl::StrCat("z_", c.name);
    std::error_code error;
    fs::create_directories(dir, error);
    if (error) return absl::PermissionDeniedError(absl::StrCat("cannot create ", dir.string()));
    for (int p = 0; p < poses; ++p) {
      const Clip& clip = in.clips[draw(in.clips.size())];
      const size_t frame = draw(clip.animation.frames.size());
      const std::vector<BoneState>& pose = clip.animation.frames[frame];
      pipeline::AttributedMesh mesh;
      PT_ASSIGN_OR_RETURN(mesh.mesh, c.character.Posed(pose, scale));
      PT_RETURN_IF_ERROR(mesh.mesh.Validate());
      pipeline::MeshLabels labels;
      labels.identity = absl::StrCat("z_", c.name);
      labels.species = "humanoid";
      labels.tree = "humanoid-24";
      labels.resolution = "train";
      labels.pose = absl::StrCat(clip.name, "#", frame);
      PT_ASSIGN_OR_RETURN(labels.keypoints, rig.Posed(pose, scale));
      PT_RETURN_IF_ERROR(pipeline::WriteMeshRecord((dir / absl::StrFormat("%04d", p)).string(),
                                                   mesh, labels, draco));
    }
  }
  std::printf("%zu identities of %d poses -> %s/train\n", in.characters.size(), poses,
              root.c_str());
  return absl::OkStatus();
}

int Run(const std::string& command) {
  const fs::path out = absl::GetFlag(FLAGS_out);
  const int count = absl::GetFlag(FLAGS_count), poses = absl::GetFlag(FLAGS_poses);
  const float scale = static_cast<float>(absl::GetFlag(FLAGS_scale));
  if ((command != "triplets" && command != "train") || absl::GetFlag(FLAGS_characters).empty() ||
      absl::GetFlag(FLAGS_animations).empty() || out.empty() || count < 1 || count > 10000 ||
      poses < 2 || poses > 10000 || !(scale > 0.0f)) {
    std::fprintf(stderr, "%s\n", std::string(absl::ProgramUsageMessage()).c_str());
    return kUsage;
  }
  absl::StatusOr<Inputs> inputs = ReadInputs();
  if (!inputs.ok()) {
    std::fprintf(stderr, "%s\n", inputs.status().ToString().c_str());
    return kInput;
  }
  std::error_code error;
  fs::create_directories(out, error);
  const absl::Status written =
      error ? absl::PermissionDeniedError(absl::StrCat("cannot create ", out.string(), ": ",
                                                       error.message()))
      : command == "triplets" ? WriteTriplets(*inputs, out, count, scale)
                              : WriteTraining(*inputs, out, poses, scale);
  if (!written.ok()) {
    std::fprintf(stderr, "%s\n", written.ToString().c_str());
    return kOutput;
  }
  return 0;
}

}  // namespace
}  // namespace posetransfer::tools

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "posetransfer-zeroad triplets|train --characters FILE --animations DIR[,DIR...] --out DIR "
      "[--count 30 | --poses 24] [--seed 1] [--scale 0.42]");
  const std::vector<char*> args = absl::ParseCommandLine(argc, argv);
  return posetransfer::tools::Run(args.size() == 2 ? args[1] : "");
}
