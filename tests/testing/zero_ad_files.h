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

}  // namespace posetransfer::testing

#endif  // POSETRANSFER_TESTS_TESTING_ZERO_AD_FILES_H_
