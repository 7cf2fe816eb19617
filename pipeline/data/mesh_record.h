// One mesh of a data set on disk: `BASE.drc` (Draco, vertex order as generated) and the
// sidecar `BASE.json`:
//   { "identity": "h_train_003", "species": "humanoid", "tree": "humanoid-24",
//     "resolution": "train" | "test", "pose": "walk#04",
//     "keypoints": [[x, y, z], ...K],              metres, the mesh's frame
//     "local_rotations": [[r00, r01, ..., r22], ...K] }   optional, row-major
// Keypoints and identity are the weak labels a trainer may read; local rotations exist
// for evaluation (truth, oracle) only.
#ifndef POSETRANSFER_PIPELINE_DATA_MESH_RECORD_H_
#define POSETRANSFER_PIPELINE_DATA_MESH_RECORD_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "pipeline/codec/draco_codec.h"
#include "pipeline/codec/vertex_attribute.h"

namespace posetransfer::pipeline {

/// K by 3 keypoints in double precision.
using Keypoints = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct MeshLabels {
  std::string identity;
  std::string species;
  std::string tree;
  std::string resolution;
  std::string pose;
  Keypoints keypoints;
  std::vector<Eigen::Matrix3d> local_rotations;  // empty when not stored
};

/// Writes BASE.drc and BASE.json (each atomically).
absl::Status WriteMeshRecord(const std::string& base, const AttributedMesh& mesh,
                             const MeshLabels& labels, const DracoEncodeOptions& options);

/// Reads only the sidecar BASE.json. NotFound / InvalidArgument with the path.
absl::StatusOr<MeshLabels> ReadMeshLabels(const std::string& base);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_DATA_MESH_RECORD_H_
