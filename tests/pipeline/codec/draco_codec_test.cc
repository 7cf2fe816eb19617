#include "pipeline/codec/draco_codec.h"

#include <algorithm>
#include <random>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"
#include "tests/testing/test_meshes.h"

namespace posetransfer::pipeline {
namespace {

using ::posetransfer::testing::IsOk;
using ::posetransfer::testing::StatusIs;
using ::testing::HasSubstr;

// Face set with each triangle rotated to start at its smallest index (winding kept).
std::multiset<std::tuple<int, int, int>> FaceSet(const Faces& F) {
  std::multiset<std::tuple<int, int, int>> out;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    while (a > std::min({a, b, c})) std::tie(a, b, c) = std::make_tuple(b, c, a);
    out.emplace(a, b, c);
  }
  return out;
}

VertexAttribute RandomWeights(int64_t rows, int columns, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  VertexAttribute a{"skin_weights", AttributeValues(rows, columns)};
  for (int64_t i = 0; i < rows; ++i) {
    for (int c = 0; c < columns; ++c) a.values(i, c) = u(rng);
    a.values.row(i) /= a.values.row(i).sum();
  }
  return a;
}

TEST(DracoCodec, SequentialLosslessKeepsEverythingExactly) {
  const Mesh mesh = testing::Shuffled(testing::Icosphere(3), 11);
  const VertexAttribute weights = RandomWeights(mesh.num_vertices(), 24, 2);
  PT_ASSERT_OK_AND_ASSIGN(const std::string bytes, EncodeDraco(mesh, {weights}));
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh decoded, DecodeDraco(bytes));
  EXPECT_EQ(decoded.mesh.V, mesh.V);
  EXPECT_EQ(decoded.mesh.F, mesh.F);
  ASSERT_EQ(decoded.attributes.size(), 1u);
  EXPECT_EQ(decoded.attributes[0].name, "skin_weights");
  EXPECT_EQ(decoded.attributes[0].values, weights.values);
}

TEST(DracoCodec, EdgebreakerRestoresVertexOrder) {
  const Mesh mesh = testing::Shuffled(testing::Icosphere(4), 5);  // 2562 vertices
  const VertexAttribute weights = RandomWeights(mesh.num_vertices(), 4, 3);
  for (int bits : {0, 14, 11}) {
    DracoEncodeOptions options{.method = DracoMethod::kEdgebreaker, .position_bits = bits};
    PT_ASSERT_OK_AND_ASSIGN(const std::string bytes, EncodeDraco(mesh, {weights}, options));
    PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh decoded, DecodeDraco(bytes));
    ASSERT_EQ(decoded.mesh.num_vertices(), mesh.num_vertices());
    // Quantization error is at most half a step of the 2-unit extent.
    const float tolerance = bits == 0 ? 0.0f : 2.0f / float(1 << bits);
    EXPECT_LE((decoded.mesh.V - mesh.V).cwiseAbs().maxCoeff(), tolerance) << bits;
    EXPECT_EQ(FaceSet(decoded.mesh.F), FaceSet(mesh.F));
    ASSERT_EQ(decoded.attributes.size(), 1u);
    EXPECT_EQ(decoded.attributes[0].values, weights.values);
  }
}

TEST(DracoCodec, QuantizationShrinksTheBitstream) {
  const Mesh mesh = testing::Icosphere(4);
  size_t previous = SIZE_MAX;
  for (int bits : {0, 16, 11}) {
    PT_ASSERT_OK_AND_ASSIGN(
        const std::string bytes,
        EncodeDraco(mesh, {}, {.method = DracoMethod::kEdgebreaker, .position_bits = bits}));
    EXPECT_LT(bytes.size(), previous) << bits;
    previous = bytes.size();
  }
}

TEST(DracoCodec, AttributeQuantizationBoundsTheError) {
  const Mesh mesh = testing::Icosphere(2);
  const VertexAttribute weights = RandomWeights(mesh.num_vertices(), 8, 4);
  PT_ASSERT_OK_AND_ASSIGN(const std::string bytes,
                          EncodeDraco(mesh, {weights}, {.attribute_bits = 12}));
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh decoded, DecodeDraco(bytes));
  ASSERT_EQ(decoded.attributes.size(), 1u);
  EXPECT_LE((decoded.attributes[0].values - weights.values).cwiseAbs().maxCoeff(), 1e-3f);
}

TEST(DracoCodec, UnreferencedVerticesFallBackToSequential) {
  Mesh mesh = testing::Icosphere(1);
  mesh.V.conservativeResize(mesh.num_vertices() + 1, 3);
  mesh.V.row(mesh.num_vertices() - 1) << 5, 5, 5;  // on no face
  PT_ASSERT_OK_AND_ASSIGN(const std::string bytes,
                          EncodeDraco(mesh, {}, {.method = DracoMethod::kEdgebreaker}));
  PT_ASSERT_OK_AND_ASSIGN(const AttributedMesh decoded, DecodeDraco(bytes));
  EXPECT_EQ(decoded.mesh.V, mesh.V);
}

TEST(DracoCodec, EncodeRefusesBadInput) {
  Mesh nan = testing::Icosphere(1);
  nan.V(3, 0) = std::nanf("");
  EXPECT_THAT(EncodeDraco(nan, {}), StatusIs(absl::StatusCode::kInvalidArgument));
  const Mesh mesh = testing::Icosphere(1);
  EXPECT_THAT(EncodeDraco(mesh, {RandomWeights(5, 2, 1)}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("one row per vertex")));
  VertexAttribute reserved = RandomWeights(mesh.num_vertices(), 1, 1);
  reserved.name = kOriginalIndexAttribute;
  EXPECT_THAT(EncodeDraco(mesh, {reserved}), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(EncodeDraco(mesh, {}, {.position_bits = 31}),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("position_bits")));
}

TEST(DracoCodec, DecodeAppliesLimits) {
  const Mesh mesh = testing::Icosphere(3);  // 642 vertices
  PT_ASSERT_OK_AND_ASSIGN(const std::string bytes, EncodeDraco(mesh, {}));
  EXPECT_THAT(DecodeDraco(bytes, {.max_bytes = 100}),
              StatusIs(absl::StatusCode::kResourceExhausted));
  EXPECT_THAT(DecodeDraco(bytes, {.limits = {.max_vertices = 641}}),
              StatusIs(absl::StatusCode::kResourceExhausted, HasSubstr("642 vertices")));
  EXPECT_THAT(DecodeDraco(bytes, {.limits = {.max_vertices = 642}}), IsOk());
}

// Found by request_fuzzer: an Edgebreaker header declaring 268 million faces made Draco
// allocate 3 GB for its corner table before reading any of them. The declared counts are
// now checked against the limits first.
TEST(DracoCodec, DecodeChecksDeclaredCountsBeforeDraco) {
  // Header (2.2, mesh, Edgebreaker, no metadata), traversal 0, 6 vertices, faces as the
  // varint d5 fe ff ff 00, no attribute data, 1 symbol, 0 splits.
  const std::string huge("DRACO\x02\x02\x01\x01\x00\x00\x00\x06\xd5\xfe\xff\xff\x00\x00\x01\x00", 21);
  EXPECT_THAT(DecodeDraco(huge), StatusIs(absl::StatusCode::kResourceExhausted,
                                          HasSubstr("declares 268435285 faces")));
  // The encoder's own streams, sequential and Edgebreaker (with metadata), pass the check.
  const Mesh mesh = testing::Icosphere(2);
  for (const DracoMethod method : {DracoMethod::kSequential, DracoMethod::kEdgebreaker}) {
    PT_ASSERT_OK_AND_ASSIGN(const std::string bytes, EncodeDraco(mesh, {}, {.method = method}));
    EXPECT_THAT(DecodeDraco(bytes, {.limits = {.max_faces = 320}}), IsOk());
    EXPECT_THAT(DecodeDraco(bytes, {.limits = {.max_faces = 319}}),
                StatusIs(absl::StatusCode::kResourceExhausted, HasSubstr("320 faces")));
  }
  // Another bitstream version is refused by name.
  std::string old = huge;
  old[6] = 1;
  EXPECT_THAT(DecodeDraco(old), StatusIs(absl::StatusCode::kInvalidArgument,
                                         HasSubstr("version 2.1")));
}

TEST(DracoCodec, DecodeRefusesEmptyTruncatedAndForeignBytes) {
  PT_ASSERT_OK_AND_ASSIGN(const std::string bytes, EncodeDraco(testing::Icosphere(2), {}));
  EXPECT_THAT(DecodeDraco(""), StatusIs(absl::StatusCode::kInvalidArgument));
  for (size_t keep = 1; keep < bytes.size(); keep += 7) {
    EXPECT_THAT(DecodeDraco(bytes.substr(0, keep)),
                StatusIs(absl::StatusCode::kInvalidArgument))
        << keep;
  }
  EXPECT_THAT(DecodeDraco("ply\nformat ascii 1.0\n"),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

// Found by draco_decode_fuzzer: a flipped bit turns the position type into bool, and
// Draco's own conversion then loads arbitrary bytes as bool (UBSan: invalid bool load).
TEST(DracoCodec, DecodeRefusesNonNumericAttributeTypes) {
  const std::string bytes(
      "\x44\x52\x41\x43\x4f\x02\x02\x01\x00\x00\x00\x08\x06\x01\x00\x02\x04\x02\x01\x04\x01"
      "\x03\x04\x03\x00\x04\x02\x00\x05\x01\x02\x05\x03\x01\x05\x00\x03\x05\x01\x01\x00\x0b"
      "\x03\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\xbf\x00"
      "\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00"
      "\x00\x00\x00\x00\x80\xbf\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x00"
      "\x3f\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\xbf",
      118);
  EXPECT_THAT(DecodeDraco(bytes), StatusIs(absl::StatusCode::kInvalidArgument));
}

}  // namespace
}  // namespace posetransfer::pipeline
