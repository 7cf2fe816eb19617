// posetransfer-triplets: builds a folder of pose-transfer triplets with exact truth from
// skinned 0 A.D. characters that share one skeleton and its animations (Debian's 0ad-data;
// scripts/zero-ad-triplets.sh fetches it and runs this), in the layout
// `posetransfer-eval --triplets` scores: NN_src.obj (the source, keeps its identity),
// NN_tgt.obj (another character, gives its pose), NN_gt.obj (the source's vertices in the
// target's pose) and triplets.tsv (which character, clip and frame each one is).
//
//   posetransfer-triplets --characters FILE --animations DIR --out DIR
//                         [--count 30] [--seed 1] [--scale 0.42]
//
// FILE: one character per line, "NAME BODY.pmd [POINT=PROP.pmd ...]" (paths relative to
// FILE's folder; '#' starts a comment). Every *.psa under DIR with the characters' bone
// count is a clip; source and target take frames of two different clips, drawn with
// `--seed`, and two different characters. Exit codes: 0 ok, 2 usage, 3 unreadable or
// invalid input, 4 failed output.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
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
#include "pipeline/codec/obj_io.h"
#include "pipeline/common/file_io.h"
#include "pipeline/common/status_macros.h"
#include "pipeline/data/zero_ad_character.h"

ABSL_FLAG(std::string, characters, "", "Characters file (required; see the top of this file).");
ABSL_FLAG(std::string, animations, "", "Folder searched for *.psa clips (required).");
ABSL_FLAG(std::string, out, "", "Output folder (required).");
ABSL_FLAG(int, count, 30, "Triplets to write.");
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
  std::string name;  // path relative to the animations folder
  ZeroAdAnimation animation;
};

absl::StatusOr<ZeroAdModel> ReadModel(const fs::path& path) {
  PT_ASSIGN_OR_RETURN(const std::string bytes, pipeline::ReadFileBytes(path.string(), kMaxFileBytes));
  absl::StatusOr<ZeroAdModel> model = pipeline::ParseZeroAdModel(bytes);
  if (!model.ok()) {
    return absl::Status(model.status().code(),
                        absl::StrCat(path.string(), ": ", model.status().message()));
  }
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
    if (!character.ok()) {
      return absl::Status(character.status().code(),
                          absl::StrCat(file.string(), ":", line_number, ": ",
                                       character.status().message()));
    }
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

// Every *.psa under `dir` (sorted by path) with `num_bones` bones; the others are counted
// in `skipped`.
absl::StatusOr<std::vector<Clip>> ReadClips(const fs::path& dir, int num_bones, int* skipped) {
  std::error_code error;
  std::vector<fs::path> paths;
  for (fs::recursive_directory_iterator it(dir, error), end; !error && it != end; it.increment(error)) {
    if (it->is_regular_file() && it->path().extension() == ".psa") paths.push_back(it->path());
  }
  if (error) return absl::NotFoundError(absl::StrCat("cannot list ", dir.string(), ": ", error.message()));
  std::sort(paths.begin(), paths.end());
  std::vector<Clip> clips;
  *skipped = 0;
  for (const fs::path& path : paths) {
    PT_ASSIGN_OR_RETURN(const std::string bytes, pipeline::ReadFileBytes(path.string(), kMaxFileBytes));
    absl::StatusOr<ZeroAdAnimation> animation = pipeline::ParseZeroAdAnimation(bytes);
    if (!animation.ok()) {
      return absl::Status(animation.status().code(),
                          absl::StrCat(path.string(), ": ", animation.status().message()));
    }
    if (animation->num_bones != num_bones) {
      ++*skipped;
      continue;
    }
    clips.push_back({fs::relative(path, dir).string(), *std::move(animation)});
  }
  if (clips.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat(dir.string(), " holds fewer than 2 clips of ", num_bones, " bones"));
  }
  return clips;
}

int Run() {
  const std::string characters_file = absl::GetFlag(FLAGS_characters);
  const std::string animations_dir = absl::GetFlag(FLAGS_animations);
  const fs::path out = absl::GetFlag(FLAGS_out);
  const int count = absl::GetFlag(FLAGS_count);
  const float scale = static_cast<float>(absl::GetFlag(FLAGS_scale));
  if (characters_file.empty() || animations_dir.empty() || out.empty() || count < 1 ||
      count > 10000 || !(scale > 0.0f)) {
    std::fprintf(stderr, "%s\n", std::string(absl::ProgramUsageMessage()).c_str());
    return kUsage;
  }
  absl::StatusOr<std::vector<NamedCharacter>> characters = ReadCharacters(characters_file);
  if (!characters.ok()) {
    std::fprintf(stderr, "%s\n", characters.status().ToString().c_str());
    return kInput;
  }
  int skipped = 0;
  absl::StatusOr<std::vector<Clip>> clips =
      ReadClips(animations_dir, (*characters)[0].character.num_bones(), &skipped);
  if (!clips.ok()) {
    std::fprintf(stderr, "%s\n", clips.status().ToString().c_str());
    return kInput;
  }
  std::error_code error;
  fs::create_directories(out, error);
  if (error) {
    std::fprintf(stderr, "cannot create %s: %s\n", out.c_str(), error.message().c_str());
    return kOutput;
  }
  // Draws with the generator's raw output (not std distributions), the same everywhere.
  std::mt19937_64 rng(absl::GetFlag(FLAGS_seed));
  auto draw = [&rng](size_t n) { return static_cast<size_t>(rng() % n); };
  const size_t num_characters = characters->size(), num_clips = clips->size();
  std::string table = "id\tsource\tsource_clip\tsource_frame\ttarget\ttarget_clip\ttarget_frame\n";
  for (int i = 0; i < count; ++i) {
    const size_t s = draw(num_characters);
    const size_t t = (s + 1 + draw(num_characters - 1)) % num_characters;
    const size_t source_clip = draw(num_clips);
    const size_t target_clip = (source_clip + 1 + draw(num_clips - 1)) % num_clips;
    const size_t source_frame = draw((*clips)[source_clip].animation.frames.size());
    const size_t target_frame = draw((*clips)[target_clip].animation.frames.size());
    const std::vector<BoneState>& source_pose = (*clips)[source_clip].animation.frames[source_frame];
    const std::vector<BoneState>& target_pose = (*clips)[target_clip].animation.frames[target_frame];
    const ZeroAdCharacter& source = (*characters)[s].character;
    const ZeroAdCharacter& target = (*characters)[t].character;
    const std::string id = absl::StrFormat("%02d", i);
    for (const auto& [suffix, character, pose] :
         {std::tuple<const char*, const ZeroAdCharacter*, const std::vector<BoneState>*>{
              "src", &source, &source_pose},
          {"tgt", &target, &target_pose},
          {"gt", &source, &target_pose}}) {
      absl::StatusOr<pipeline::Mesh> mesh = character->Posed(*pose, scale);
      absl::Status written = mesh.status();
      if (written.ok()) written = mesh->Validate();
      if (written.ok()) {
        written = pipeline::WriteFileAtomically((out / absl::StrCat(id, "_", suffix, ".obj")).string(),
                                                pipeline::FormatObj(*mesh));
      }
      if (!written.ok()) {
        std::fprintf(stderr, "triplet %s (%s): %s\n", id.c_str(), suffix, written.ToString().c_str());
        return kOutput;
      }
    }
    absl::StrAppend(&table, id, "\t", (*characters)[s].name, "\t", (*clips)[source_clip].name, "\t",
                    source_frame, "\t", (*characters)[t].name, "\t", (*clips)[target_clip].name,
                    "\t", target_frame, "\n");
  }
  if (absl::Status written = pipeline::WriteFileAtomically((out / "triplets.tsv").string(), table);
      !written.ok()) {
    std::fprintf(stderr, "%s\n", written.ToString().c_str());
    return kOutput;
  }
  int fewest = 1 << 30, most = 0;
  for (const NamedCharacter& c : *characters) {
    fewest = std::min(fewest, c.character.num_vertices());
    most = std::max(most, c.character.num_vertices());
  }
  std::printf("%d triplets of %zu characters (%d-%d vertices) and %zu clips (%d of another "
              "skeleton skipped) -> %s\n",
              count, num_characters, fewest, most, num_clips, skipped, out.c_str());
  return 0;
}

}  // namespace
}  // namespace posetransfer::tools

int main(int argc, char** argv) {
  absl::SetProgramUsageMessage(
      "posetransfer-triplets --characters FILE --animations DIR --out DIR [--count 30] "
      "[--seed 1] [--scale 0.42]");
  absl::ParseCommandLine(argc, argv);
  return posetransfer::tools::Run();
}
