// The posetransfer commands. Each takes the parsed options and its positional arguments
// and returns an ExitCode (cli_options.h), having printed what went wrong.
#ifndef POSETRANSFER_CLIENT_COMMANDS_H_
#define POSETRANSFER_CLIENT_COMMANDS_H_

#include <string>
#include <vector>

#include "client/cli_options.h"

namespace posetransfer::client {

/// transfer SOURCE TARGET -o OUT: the source in the target's pose.
int RunTransfer(const CliOptions& options, const std::vector<std::string>& args);
/// motion SOURCE TARGET... -o OUT_DIR: one output frame per target pose.
int RunMotion(const CliOptions& options, const std::vector<std::string>& args);
/// analyze MESH -o OUT.glb: the mesh with its predicted skeleton and weights as a skin.
int RunAnalyze(const CliOptions& options, const std::vector<std::string>& args);
/// models: every model version the server knows, with its state.
int RunModels(const CliOptions& options, const std::vector<std::string>& args);
/// health: SERVING or not (for --model, that model).
int RunHealth(const CliOptions& options, const std::vector<std::string>& args);

}  // namespace posetransfer::client

#endif  // POSETRANSFER_CLIENT_COMMANDS_H_
