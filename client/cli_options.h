// Everything the posetransfer commands take from the command line (cli_main.cc fills it).
#ifndef POSETRANSFER_CLIENT_CLI_OPTIONS_H_
#define POSETRANSFER_CLIENT_CLI_OPTIONS_H_

#include <cstdint>
#include <optional>
#include <string>

#include "pipeline/geometry/canonical_frame.h"

namespace posetransfer::client {

/// Exit codes of every command (documented in the README and --help).
enum ExitCode { kOk = 0, kUsage = 2, kFile = 3, kRefused = 4, kUnavailable = 5 };

struct CliOptions {
  std::string server = "127.0.0.1:50051";  // host:port of posetransfer-server
  double deadline_seconds = 120;           // per RPC
  std::string model;                       // empty: the server's default model
  int64_t version = 0;                     // 0: the newest available version
  pipeline::UpAxis up = pipeline::UpAxis::kPlusY;  // up axis of every input mesh
  std::optional<pipeline::UpAxis> forward;  // axis the input characters face; unset: estimated
  // transfer and motion: the axis the source faces and the one every target faces
  // (--source_forward, --target_forward; each `forward` where not given).
  std::optional<pipeline::UpAxis> source_forward, target_forward;
  bool keep_orientation = false;           // keep the source's global orientation
  int fit_steps = -1;                      // surface fit steps (server-side; -1: its default)
  std::string out;                         // -o: output file (or folder for motion)
  std::string weights;                     // optional .csv / .npy of skinning weights
  // Rig files (rig_file.h): sent with the source / target (transfer; motion: the source);
  // analyze: written (rig_out).
  std::string source_rig, target_rig, rig_out;
  std::string joint_map;  // renames the bones of a glTF --source_rig / --target_rig
  std::string preview;                     // optional PNG: source | target | result
  std::string bvh;                         // motion: optional BVH of the joint rotations
  double fps = 30;                         // motion: frame rate of BVH and glTF sampling
  int batch = 32;                          // motion: targets per TransferMotion call
  std::string format;                      // motion: frame extension; empty = the source's
  // TLS: the CA that signed the server's certificate; a client certificate and key for
  // servers that require one. All empty: plaintext.
  std::string tls_ca, tls_cert, tls_key;
  /// Bearer token sent with every call (from $POSETRANSFER_TOKEN or --token_file, never
  /// a flag value that `ps` would show); empty: none.
  std::string token;
};

/// Prints "posetransfer: <message>" to stderr and returns `code`.
int Fail(int code, const std::string& message);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_CLI_OPTIONS_H_
