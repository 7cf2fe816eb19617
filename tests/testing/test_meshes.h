// Small meshes for tests.
#ifndef POSETRANSFER_TESTS_TESTING_TEST_MESHES_H_
#define POSETRANSFER_TESTS_TESTING_TEST_MESHES_H_

#include <cstdint>
#include <string>

#include "pipeline/geometry/mesh.h"

namespace posetransfer::testing {

/// Unit icosphere (radius 1, centred at the origin) after `subdivisions` rounds of 4:1
/// splits: 12, 42, 162, 642, 2562, 10242 vertices for 0..5.
pipeline::Mesh Icosphere(int subdivisions);

/// Copy of `mesh` with vertices shuffled by a seeded permutation and faces renumbered.
pipeline::Mesh Shuffled(const pipeline::Mesh& mesh, uint32_t seed);

/// Path of a file in ../shared/data/real-dev relative to the project root, taken from
/// the POSETRANSFER_SOURCE_DIR compile definition.
std::string RealDevPath(const std::string& file);

}  // namespace posetransfer::testing

#endif  // POSETRANSFER_TESTS_TESTING_TEST_MESHES_H_
