#include "server/status_conversion.h"

#include <cstdint>
#include <optional>
#include <string>

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace posetransfer::server {
namespace {

constexpr char kFieldPayload[] = "type.googleapis.com/posetransfer.v1.Field";

// Length (1-4) of the well-formed UTF-8 sequence at text[i], or 0 when there is none.
size_t Utf8SequenceLength(absl::string_view text, size_t i) {
  const auto byte = [&](size_t j) { return static_cast<unsigned char>(text[j]); };
  const unsigned char lead = byte(i);
  if (lead < 0x80) return 1;
  // Sequence length from the lead byte, and the smallest code point of that length
  // (shorter, overlong forms are malformed).
  size_t length;
  uint32_t low;
  if ((lead & 0xE0) == 0xC0) {
    length = 2;
    low = 0x80;
  } else if ((lead & 0xF0) == 0xE0) {
    length = 3;
    low = 0x800;
  } else if ((lead & 0xF8) == 0xF0) {
    length = 4;
    low = 0x10000;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  uint32_t code = lead & (0x7F >> length);
  for (size_t j = i + 1; j < i + length; ++j) {
    if ((byte(j) & 0xC0) != 0x80) return 0;
    code = (code << 6) | (byte(j) & 0x3F);
  }
  const bool surrogate = code >= 0xD800 && code <= 0xDFFF;
  return code < low || code > 0x10FFFF || surrogate ? 0 : length;
}

}  // namespace

std::string ValidUtf8(absl::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const size_t length = Utf8SequenceLength(text, i);
    if (length == 0) {
      absl::StrAppend(&out, "\\x", absl::Hex(static_cast<unsigned char>(text[i]), absl::kZeroPad2));
      ++i;
    } else {
      out.append(text.data() + i, length);
      i += length;
    }
  }
  return out;
}

absl::Status WithField(const absl::Status& status, absl::string_view field) {
  if (status.ok()) return status;
  absl::Status out(status.code(), absl::StrCat(field, ": ", status.message()));
  out.SetPayload(kFieldPayload, absl::Cord(field));
  return out;
}

std::string FieldOf(const absl::Status& status) {
  const auto field = status.GetPayload(kFieldPayload);
  return field ? std::string(*field) : std::string();
}

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  // absl and gRPC share the canonical code numbering.
  const auto code = static_cast<grpc::StatusCode>(status.code());
  // Messages may quote what a client sent (a Draco attribute's name); protobuf strings
  // and many clients need UTF-8.
  const std::string message = ValidUtf8(status.message());
  const std::string field = ValidUtf8(FieldOf(status));
  if (field.empty()) return grpc::Status(code, message);
  google::rpc::BadRequest bad_request;
  auto* violation = bad_request.add_field_violations();
  violation->set_field(field);
  violation->set_description(message);
  google::rpc::Status details;
  details.set_code(static_cast<int>(code));
  details.set_message(message);
  details.add_details()->PackFrom(bad_request);
  return grpc::Status(code, message, details.SerializeAsString());
}

}  // namespace posetransfer::server
