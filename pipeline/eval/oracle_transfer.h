// The oracle transfer: true keypoints, true twist, true root orientation and true
// skinning weights through the project's IK, FK and LBS. For rest-pose sources it must
// reproduce the truth to float precision; for posed sources its error is the floor of any
// LBS-based method (skinning a posed mesh with rest-pose weights).
#ifndef POSETRANSFER_PIPELINE_EVAL_ORACLE_TRANSFER_H_
#define POSETRANSFER_PIPELINE_EVAL_ORACLE_TRANSFER_H_

#include <vector>

#include <Eigen/Core>

#include "pipeline/codec/vertex_attribute.h"
#include "pipeline/data/mesh_record.h"
#include "pipeline/geometry/mesh.h"
#include "pipeline/skeleton/kinematic_tree.h"

namespace posetransfer::pipeline {

struct OracleResult {
  Vertices V;           // #V by 3, the source's frame and order
  Keypoints keypoints;  // K by 3 posed joints
};

/// `source_V` (#V by 3) posed as in `source` (keypoints and local rotations), weights
/// `W` (#V by K); the target's keypoints and rotations in `target`. `use_twist` false
/// runs the IK without twist (the oracle-no-twist baseline).
OracleResult OracleTransfer(const KinematicTree& tree, const Vertices& source_V,
                            const AttributeValues& W, const MeshLabels& source,
                            const MeshLabels& target, bool use_twist);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_EVAL_ORACLE_TRANSFER_H_
