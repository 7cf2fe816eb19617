// posetransfer: the command-line client of posetransfer-server (no LibTorch).
// `posetransfer help` lists the commands; `posetransfer COMMAND --help` explains one.
// Exit codes: 0 ok, 2 usage, 3 input/output file, 4 the server refused the request,
// 5 the server is unavailable (unreachable, draining, deadline).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "absl/flags/flag.h"
#include "absl/flags/parse.h"
#include "absl/flags/reflection.h"
#include "absl/flags/usage.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "client/cli_options.h"
#include "pipeline/common/file_io.h"
#include "client/commands.h"

ABSL_FLAG(std::string, server, "127.0.0.1:50051", "posetransfer-server address (host:port)");
ABSL_FLAG(double, deadline, 120, "seconds to wait for each server call");
ABSL_FLAG(std::string, o, "", "output: a mesh file (.obj .ply .drc .glb .gltf), a folder for motion");
ABSL_FLAG(std::string, model, "", "model name; empty: the server's default model");
ABSL_FLAG(int64_t, version, 0, "model version (0 = the newest available)");
ABSL_FLAG(std::string, up, "+y", "up axis of the input meshes: +y, +z, -z, +x, ... (glTF is +y)");
ABSL_FLAG(std::string, forward, "",
          "axis the input characters face (+z for glTF characters); empty: estimated by the model");
ABSL_FLAG(std::string, source_forward, "",
          "transfer, motion: axis the source faces, where it differs from --forward");
ABSL_FLAG(std::string, target_forward, "",
          "transfer, motion: axis the target (every target) faces, where it differs from --forward");
ABSL_FLAG(bool, keep_orientation, false, "keep the source's global orientation");
ABSL_FLAG(int32_t, fit_steps, -1,
          "steps of the surface fit (0-200; 0: none; -1: the server's default, 1 step): the "
          "target's keypoints are moved until the result overlays the target; closer results, "
          "about 10 ms a step on the server");
ABSL_FLAG(std::string, weights, "", "also write the skinning weights: W.csv or W.npy (V x K)");
ABSL_FLAG(std::string, source_rig, "",
          "the source's own rig, used in place of the predicted one: a JSON rig file (model "
          "joint names -> x, y, z in the mesh file's frame, optionally name -> one weight per "
          "vertex; analyze --rig_out writes one) or a skinned .glb/.gltf of the same mesh "
          "(its skin, bones renamed by --joint_map)");
ABSL_FLAG(std::string, target_rig, "",
          "the target's own joints, a rig as --source_rig (its weights are not sent: a "
          "target's are not used)");
ABSL_FLAG(std::string, joint_map, "",
          "a JSON object renaming a glTF rig's bones to the model's joints, e.g. "
          "{\"mixamorig:Hips\": \"pelvis\", ...}; the weights of bones it leaves out go to "
          "their nearest mapped ancestor");
ABSL_FLAG(std::string, rig_out, "",
          "analyze: also write the predicted joints and weights as a JSON rig file "
          "(for --source_rig / --target_rig)");
ABSL_FLAG(std::string, preview, "", "also render source | target | result to this PNG");
ABSL_FLAG(std::string, bvh, "", "motion: also write the transferred joint rotations as BVH");
ABSL_FLAG(double, fps, 30, "motion: frames per second of glTF animations and of the BVH");
ABSL_FLAG(int32_t, batch, 32, "motion: target poses per server call (1-256)");
ABSL_FLAG(std::string, format, "", "motion: extension of the frames (obj, glb, ...); empty: the source's");
ABSL_FLAG(std::string, tls_ca, "", "PEM CA of the server's certificate: connect with TLS");
ABSL_FLAG(std::string, tls_cert, "", "PEM client certificate, for servers that require one");
ABSL_FLAG(std::string, tls_key, "", "PEM private key of --tls_cert");
ABSL_FLAG(std::string, token_file, "",
          "file holding the bearer token ($POSETRANSFER_TOKEN, when set, is used instead)");

namespace posetransfer::client {

namespace {

struct Command {
  const char* name;
  int (*run)(const CliOptions&, const std::vector<std::string>&);
  const char* usage;
  const char* brief;
  const char* summary;
  std::vector<const char*> flags;
};

const std::vector<Command>& Commands() {
  static const auto* commands = new std::vector<Command>{
      {"transfer", RunTransfer, "transfer SOURCE TARGET -o OUT", "the source in the target's pose",
       "Writes SOURCE (whose identity and shape are kept) in the pose of TARGET.\n"
       "Inputs and OUT: .obj .ply .drc .glb .gltf. OUT keeps SOURCE's vertex order. A glTF OUT of\n"
       "a glTF SOURCE keeps its rig, materials and UVs; of any other SOURCE it carries the\n"
       "predicted skeleton and weights as a skin. A rigged character's own joints (and a\n"
       "source's weights) replace the predicted ones with --source_rig / --target_rig.",
       {"o", "weights", "preview", "source_rig", "target_rig", "joint_map", "model", "version", "up", "forward", "source_forward", "target_forward", "keep_orientation", "fit_steps", "server", "deadline", "tls_ca", "tls_cert", "tls_key", "token_file"}},
      {"motion", RunMotion, "motion SOURCE TARGET... -o OUT_DIR", "one frame per target pose (+ BVH)",
       "Writes OUT_DIR/frame_NNNN.EXT, SOURCE in the pose of each target, with a progress bar.\n"
       "A TARGET is a mesh file, a folder of mesh files (sorted by name), or a glTF file with an\n"
       "animation (sampled at --fps). The source is analysed once on the server.",
       {"o", "format", "bvh", "fps", "batch", "source_rig", "joint_map", "model", "version", "up", "forward", "source_forward", "target_forward",
        "keep_orientation", "fit_steps",
        "server", "deadline", "tls_ca", "tls_cert", "tls_key", "token_file"}},
      {"analyze", RunAnalyze, "analyze MESH -o OUT.glb", "an automatic rig (glTF skin)",
       "Writes MESH with its predicted skeleton and skinning weights as a glTF skin\n"
       "(JOINTS_0 / WEIGHTS_0): an automatic rig. --rig_out also writes it as a JSON rig\n"
       "file, which transfer and motion take back (corrected, or as it is) with --source_rig.",
       {"o", "weights", "rig_out", "model", "version", "up", "forward", "server", "deadline", "tls_ca", "tls_cert", "tls_key", "token_file"}},
      {"models", RunModels, "models", "the server's models and their states", "Lists every model version on the server and its state.",
       {"server", "deadline", "tls_ca", "tls_cert", "tls_key", "token_file"}},
      {"health", RunHealth, "health [--model NAME]", "is the server (or a model) serving",
       "Prints SERVING (exit 0) or the server's state (exit 5); with --model, for that model.",
       {"model", "server", "deadline", "tls_ca", "tls_cert", "tls_key", "token_file"}},
  };
  return *commands;
}

constexpr const char* kExitCodes =
    "The bearer token for servers that require one comes from $POSETRANSFER_TOKEN or --token_file.\n"
    "Exit codes: 0 ok, 2 usage, 3 input or output file, 4 refused by the server,\n"
    "5 server unavailable (unreachable, draining, deadline exceeded).\n";

void PrintOverview() {
  std::printf("posetransfer: moves the pose of one 3D character onto another, through posetransfer-server.\n\n");
  for (const Command& c : Commands()) std::printf("  posetransfer %-36s %s\n", c.usage, c.brief);
  std::printf("\n`posetransfer COMMAND --help` explains a command and its flags.\n%s", kExitCodes);
}

void PrintHelp(const Command& c) {
  std::printf("usage: posetransfer %s [flags]\n\n%s\n\nflags:\n", c.usage, c.summary);
  for (const char* name : c.flags) {
    const absl::CommandLineFlag* flag = absl::FindCommandLineFlag(name);
    if (flag == nullptr) continue;
    const std::string fallback = flag->DefaultValue();
    std::printf("  --%-18s %s%s\n", name, flag->Help().c_str(),
                fallback.empty() ? "" : absl::StrCat(" (default: ", fallback, ")").c_str());
  }
  std::printf("\n%s", kExitCodes);
}

const Command* FindCommand(const std::string& name) {
  for (const Command& c : Commands()) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

// The bearer token: $POSETRANSFER_TOKEN, else the first line of --token_file.
absl::StatusOr<std::string> Token() {
  if (const char* env = std::getenv("POSETRANSFER_TOKEN"); env != nullptr && *env != '\0') {
    return std::string(absl::StripAsciiWhitespace(env));
  }
  const std::string path = absl::GetFlag(FLAGS_token_file);
  if (path.empty()) return std::string();
  absl::StatusOr<std::string> text = pipeline::ReadFileBytes(path, 1 << 16);
  if (!text.ok()) return absl::Status(text.status().code(), absl::StrCat("--token_file: ", text.status().message()));
  return std::string(absl::StripAsciiWhitespace(absl::string_view(*text).substr(0, text->find('\n'))));
}

CliOptions OptionsFromFlags(pipeline::UpAxis up, std::string token) {
  CliOptions o;
  o.token = std::move(token);
  o.tls_ca = absl::GetFlag(FLAGS_tls_ca);
  o.tls_cert = absl::GetFlag(FLAGS_tls_cert);
  o.tls_key = absl::GetFlag(FLAGS_tls_key);
  o.server = absl::GetFlag(FLAGS_server);
  o.deadline_seconds = absl::GetFlag(FLAGS_deadline);
  o.out = absl::GetFlag(FLAGS_o);
  o.model = absl::GetFlag(FLAGS_model);
  o.version = absl::GetFlag(FLAGS_version);
  o.up = up;
  o.keep_orientation = absl::GetFlag(FLAGS_keep_orientation);
  o.fit_steps = absl::GetFlag(FLAGS_fit_steps);
  o.weights = absl::GetFlag(FLAGS_weights);
  o.preview = absl::GetFlag(FLAGS_preview);
  o.source_rig = absl::GetFlag(FLAGS_source_rig);
  o.target_rig = absl::GetFlag(FLAGS_target_rig);
  o.rig_out = absl::GetFlag(FLAGS_rig_out);
  o.joint_map = absl::GetFlag(FLAGS_joint_map);
  o.bvh = absl::GetFlag(FLAGS_bvh);
  o.fps = absl::GetFlag(FLAGS_fps);
  o.batch = absl::GetFlag(FLAGS_batch);
  o.format = absl::GetFlag(FLAGS_format);
  return o;
}

int Main(int argc, char** argv) {
  // Help is per command, so --help is taken out before the flags are parsed.
  bool help = false;
  std::vector<char*> kept;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool is_help = arg == "--help" || arg == "-h" || arg == "-help" || arg == "--helpfull";
    help = help || (i > 0 && is_help);
    if (i == 0 || !is_help) kept.push_back(argv[i]);
  }
  absl::SetProgramUsageMessage("posetransfer COMMAND ... (posetransfer help)");
  std::vector<char*> positional = absl::ParseCommandLine(static_cast<int>(kept.size()), kept.data());
  std::vector<std::string> args(positional.begin() + 1, positional.end());
  if (!args.empty() && args[0] == "help") {
    help = true;
    args.erase(args.begin());
  }
  if (help) {
    const Command* c = args.empty() ? nullptr : FindCommand(args[0]);
    c ? PrintHelp(*c) : PrintOverview();
    return kOk;
  }
  if (args.empty()) {
    PrintOverview();
    return kUsage;
  }
  const Command* command = FindCommand(args[0]);
  if (command == nullptr) {
    return Fail(kUsage, absl::StrCat("unknown command '", args[0],
                                     "' (transfer, motion, analyze, models, health; see posetransfer help)"));
  }
  args.erase(args.begin());
  absl::StatusOr<pipeline::UpAxis> up = pipeline::ParseUpAxis(absl::GetFlag(FLAGS_up));
  if (!up.ok()) return Fail(kUsage, absl::StrCat("--up: ", up.status().message()));
  std::optional<pipeline::UpAxis> forward[3];  // --forward, --source_forward, --target_forward
  const std::pair<const char*, const absl::Flag<std::string>*> forward_flags[3] = {
      {"forward", &FLAGS_forward}, {"source_forward", &FLAGS_source_forward},
      {"target_forward", &FLAGS_target_forward}};
  for (int i = 0; i < 3; ++i) {
    absl::StatusOr<std::optional<pipeline::UpAxis>> axis =
        pipeline::ParseForwardAxis(absl::GetFlag(*forward_flags[i].second), *up);
    if (!axis.ok()) {
      return Fail(kUsage, absl::StrCat("--", forward_flags[i].first, ": ", axis.status().message()));
    }
    forward[i] = *axis;
  }
  absl::StatusOr<std::string> token = Token();
  if (!token.ok()) return Fail(kFile, std::string(token.status().message()));
  CliOptions options = OptionsFromFlags(*up, *std::move(token));
  options.forward = forward[0];
  options.source_forward = forward[1].has_value() ? forward[1] : forward[0];
  options.target_forward = forward[2].has_value() ? forward[2] : forward[0];
  return command->run(options, args);
}

}  // namespace
}  // namespace posetransfer::client

int main(int argc, char** argv) { return posetransfer::client::Main(argc, argv); }
