#include "pipeline/eval/triplet_variants.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace posetransfer::pipeline {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A column of `rows` + 1 rings of 4 vertices, 1 apart, from y = 0 up, with the quads
// between neighbouring rings as triangles: a body `rows` tall.
Mesh Column(int rows) {
  Mesh m;
  m.V.resize(4 * (rows + 1), 3);
  for (int r = 0; r <= rows; ++r) {
    m.V.row(4 * r + 0) << 0, r, 0;
    m.V.row(4 * r + 1) << 1, r, 0;
    m.V.row(4 * r + 2) << 1, r, 1;
    m.V.row(4 * r + 3) << 0, r, 1;
  }
  m.F.resize(8 * rows, 3);
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < 4; ++k) {
      const int a = 4 * r + k, b = 4 * r + (k + 1) % 4;
      m.F.row(8 * r + 2 * k) << a, b, b + 4;
      m.F.row(8 * r + 2 * k + 1) << a, b + 4, a + 4;
    }
  }
  return m;
}

TEST(TripletVariants, ParsesTheKnownNames) {
  EXPECT_EQ(*ParseTripletVariant(""), TripletVariant::kAsIs);
  EXPECT_EQ(*ParseTripletVariant("lowpoly"), TripletVariant::kLowPoly);
  EXPECT_EQ(*ParseTripletVariant("headless"), TripletVariant::kHeadless);
  EXPECT_THAT(ParseTripletVariant("decimated").status().message(), HasSubstr("lowpoly, headless"));
}

TEST(TripletVariants, GridClustersMergeEachCellIntoItsMean) {
  Vertices V(4, 3);
  V << 0, 0, 0,  //
      0.2f, 0, 0,  //
      4, 0, 0,     //
      3.9f, 0.1f, 0;
  // Cells of side 4 / 2 = 2: x in [0, 2) and [2, 4].
  const VertexClusters c = GridClusters(V, 2);
  EXPECT_EQ(c.count, 2);
  EXPECT_THAT(c.label, ElementsAre(0, 0, 1, 1));
  Mesh mesh{V, Faces(0, 3)};
  const Mesh merged = MergeClusters(mesh, c);
  ASSERT_EQ(merged.num_vertices(), 2);
  EXPECT_FLOAT_EQ(merged.V(0, 0), 0.1f);
  EXPECT_FLOAT_EQ(merged.V(1, 0), 3.95f);
  EXPECT_FLOAT_EQ(merged.V(1, 1), 0.05f);
}

TEST(TripletVariants, MergingDropsCollapsedAndRepeatedFaces) {
  const Mesh column = Column(4);  // 20 vertices, 32 faces, 4 tall and 1 wide
  // Cells of side 2: each ring's 4 corners share a cell, so every face collapses.
  EXPECT_EQ(MergeClusters(column, GridClusters(column.V, 2)).num_faces(), 0);
  // Cells of side 0.5 keep every vertex apart: the column comes back whole.
  const Mesh fine = MergeClusters(column, GridClusters(column.V, 8));
  EXPECT_EQ(fine.num_vertices(), 20);
  EXPECT_EQ(fine.num_faces(), 32);
  EXPECT_TRUE(fine.Validate().ok());
}

TEST(TripletVariants, KeepVerticesRemapsTheFacesLeft) {
  const Mesh column = Column(2);  // rings at y = 0, 1, 2
  std::vector<bool> keep(12, true);
  for (int i = 8; i < 12; ++i) keep[i] = false;  // the top ring
  const Mesh cut = KeepVertices(column, keep);
  EXPECT_EQ(cut.num_vertices(), 8);
  EXPECT_EQ(cut.num_faces(), 8);  // the lower band of quads
  EXPECT_EQ(cut.F.maxCoeff(), 7);
  EXPECT_TRUE(cut.Validate().ok());
  EXPECT_EQ(cut.V.row(5), column.V.row(5));
}

TEST(TripletVariants, TheHeadIsWhatIsOnTopInMostPoses) {
  const Mesh upright = Column(10);  // heights 0..10; above 8.4: the rings at 9 and 10
  Mesh lying = upright;             // one pose on its side: the "head" is not on top
  lying.V.col(1).swap(lying.V.col(0));
  const std::vector<const Vertices*> poses = {&upright.V, &upright.V, &lying.V};
  const std::vector<bool> head = HeadVertices(poses);
  for (int i = 0; i < 44; ++i) EXPECT_EQ(head[i], i >= 36) << "vertex " << i;
}

TEST(TripletVariants, TheTruthLosesAndMergesWhatItsSourceDoes) {
  std::vector<Triplet> triplets;
  for (int i = 0; i < 3; ++i) {
    Triplet t;
    t.id = std::to_string(i);
    t.source = Column(10);
    t.target = Column(6);
    t.truth = t.source;
    t.truth.V.col(0).array() += 5.0f;  // the same body moved: the truth of a translation
    triplets.push_back(t);
  }
  std::vector<Triplet> headless = triplets;
  ASSERT_TRUE(ApplyTripletVariant(TripletVariant::kHeadless, headless).ok());
  EXPECT_EQ(headless[0].source.num_vertices(), 36);
  EXPECT_EQ(headless[0].truth.num_vertices(), 36);
  EXPECT_EQ(headless[0].target.num_vertices(), 24);  // rings 0..5 of 0..6 stay (6 > 5.04)
  EXPECT_TRUE((headless[0].truth.V.col(0).array() - headless[0].source.V.col(0).array() == 5.0f).all());

  std::vector<Triplet> lowpoly = triplets;
  ASSERT_TRUE(ApplyTripletVariant(TripletVariant::kLowPoly, lowpoly).ok());
  EXPECT_EQ(lowpoly[0].source.num_vertices(), lowpoly[0].truth.num_vertices());
  EXPECT_TRUE((lowpoly[0].truth.V.col(0).array() - lowpoly[0].source.V.col(0).array() - 5.0f)
                  .abs()
                  .maxCoeff() < 1e-5f);
}

TEST(TripletVariants, RefusesWhatItCannotVary) {
  std::vector<Triplet> one(1);
  one[0].id = "07";
  one[0].source = Column(4);
  one[0].target = Column(4);
  one[0].truth = Column(3);
  EXPECT_THAT(ApplyTripletVariant(TripletVariant::kLowPoly, one).message(),
              HasSubstr("triplet 07: the truth has 16 vertices, its source 20"));
  one[0].truth = one[0].source;
  // One character in two meshes: too few poses to find its head.
  EXPECT_THAT(ApplyTripletVariant(TripletVariant::kHeadless, one).message(),
              HasSubstr("needs 3 poses at least"));
}

}  // namespace
}  // namespace posetransfer::pipeline
