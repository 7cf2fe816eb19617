#include "client/cli_options.h"

#include <cstdio>

namespace posetransfer::client {

int Fail(int code, const std::string& message) {
  std::fprintf(stderr, "posetransfer: %s\n", message.c_str());
  return code;
}

}  // namespace posetransfer::client
