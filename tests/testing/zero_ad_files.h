// Writes 0 A.D. PMD and PSA bytes for tests (pipeline/codec/zero_ad_model.h reads them).
#ifndef POSETRANSFER_TESTS_TESTING_ZERO_AD_FILES_H_
#define POSETRANSFER_TESTS_TESTING_ZERO_AD_FILES_H_

#include <string>
#include <vector>

#include "pipeline/codec/zero_ad_model.h"

namespace posetransfer::testing {

/// PMD version 4 bytes of `model` (one UV set of zeros, zero normals). A model without
/// `bones` writes 0xFF bone bytes and zero weights.
std::string PmdBytes(const pipeline::ZeroAdModel& model);

/// PSA version 1 bytes of `animation`.
std::string PsaBytes(const pipeline::ZeroAdAnimation& animation);

/// A two-bone model: bone 0 at the origin, bone 1 at (0, 1, 0), both unrotated; vertices
/// (0,0,0), (1,0,0) on bone 0, (0,2,0) on bone 1, (1,1,0) half on each, and a copy of
/// vertex 0 (same position and skinning); a prop point "head" on bone 1 at (0, 0.5, 0).
pipeline::ZeroAdModel TwoBoneModel();

/// A 46-bone body (0 A.D.'s biped skeleton) in a file's left-handed frame, facing -Z:
/// hip, spine, spine1 and chest up the Y axis at 2.2, 2.4, 2.55 and 2.8, the neck at 3.6,
/// the thighs at (+-0.2, 2.3, 0), the ankles at (+-0.4, 0.1, 0) with two foot vertices
/// each (the left's foremost at z = -0.5, the right's at -0.4), every other bone at
/// (0, 3, 0), and a vertex on the hip.
pipeline::ZeroAdModel BipedModel();

}  // namespace posetransfer::testing

#endif  // POSETRANSFER_TESTS_TESTING_ZERO_AD_FILES_H_
