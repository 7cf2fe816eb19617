#include "client/weights_file.h"

#include <cstring>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "pipeline/common/file_io.h"

namespace posetransfer::client {
namespace {

std::string Csv(const std::vector<std::string>& names, const pipeline::AttributeValues& W) {
  std::string out = absl::StrCat(absl::StrJoin(names, ","), "\n");
  for (int64_t v = 0; v < W.rows(); ++v) {
    for (int64_t k = 0; k < W.cols(); ++k) absl::StrAppend(&out, k ? "," : "", W(v, k));
    out += "\n";
  }
  return out;
}

// NPY format 1.0: magic, version, little-endian header length, a Python dict literal
// padded with spaces to a multiple of 64 bytes and ended by '\n', then the raw data.
std::string Npy(const pipeline::AttributeValues& W) {
  std::string header = absl::StrCat("{'descr': '<f4', 'fortran_order': False, 'shape': (", W.rows(),
                                    ", ", W.cols(), "), }");
  const size_t preamble = 10;
  header.append(64 - (preamble + header.size() + 1) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  out += header;
  const size_t bytes = static_cast<size_t>(W.size()) * sizeof(float);
  const size_t at = out.size();
  out.resize(at + bytes);
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "NPY data is written as <f4");
  std::memcpy(out.data() + at, W.data(), bytes);  // row-major = C order
  return out;
}

}  // namespace

absl::Status CheckWeightsPath(absl::string_view path) {
  const std::string lower = absl::AsciiStrToLower(path);
  if (absl::EndsWith(lower, ".csv") || absl::EndsWith(lower, ".npy")) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("weights file '", path, "': use .csv or .npy"));
}

absl::Status WriteWeightsFile(const std::string& path, const std::vector<std::string>& joint_names,
                              const pipeline::AttributeValues& weights) {
  if (absl::Status s = CheckWeightsPath(path); !s.ok()) return s;
  if (static_cast<int64_t>(joint_names.size()) != weights.cols()) {
    return absl::InvalidArgumentError(absl::StrCat("weights: ", weights.cols(), " columns for ",
                                                   joint_names.size(), " joint names"));
  }
  const bool npy = absl::EndsWith(absl::AsciiStrToLower(path), ".npy");
  return pipeline::WriteFileAtomically(path, npy ? Npy(weights) : Csv(joint_names, weights));
}

}  // namespace posetransfer::client
