// libFuzzer target for the upload decode path: Draco bytes -> validated mesh.
// Built when the compiler is clang (scripts/test.sh --sanitize builds and runs it).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include "absl/strings/string_view.h"

#include "pipeline/codec/mesh_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const absl::string_view bytes(reinterpret_cast<const char*>(data), size);
  const auto decoded = posetransfer::pipeline::DecodeMeshBytes(
      bytes, {.max_bytes = 1 << 20, .limits = {.max_vertices = 20000, .max_faces = 40000}});
  // A mesh that comes back must be one the rest of the pipeline can use.
  if (decoded.ok() && !decoded->mesh.Validate().ok()) std::abort();
  return 0;
}
