// A character assembled from 0 A.D. files (pipeline/codec/zero_ad_model.h): a skinned
// body, and rigid props (a head, say) attached at the body's prop points, posed by
// the body's skeleton. Used to build pose-transfer triplets with exact truth from
// characters that share a skeleton and its animations (tools/triplets_main.cc).
#ifndef POSETRANSFER_PIPELINE_DATA_ZERO_AD_CHARACTER_H_
#define POSETRANSFER_PIPELINE_DATA_ZERO_AD_CHARACTER_H_

#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "pipeline/codec/zero_ad_model.h"
#include "pipeline/geometry/mesh.h"

namespace posetransfer::pipeline {

class ZeroAdCharacter {
 public:
  /// `props`: (prop point name, model without bones) pairs. The files split vertices
  /// along texture seams; vertices of one part that coincide in the bind pose and carry
  /// the same skinning are merged into one (the first in file order), as a client's
  /// welded mesh would hold them. NotFound for a prop point the body lacks,
  /// InvalidArgument for a body without bones or a prop with bones.
  static absl::StatusOr<ZeroAdCharacter> Make(
      ZeroAdModel body, std::vector<std::pair<std::string, ZeroAdModel>> props);

  int num_bones() const { return static_cast<int>(body_.bind_states.size()); }
  /// The body, its coincident vertices merged.
  const ZeroAdModel& body() const { return body_; }
  /// Vertices of every posed mesh: the body's merged vertices, then each prop's.
  int num_vertices() const { return num_vertices_; }

  /// The character with its bones in `pose` (B states, model frame), every position
  /// times `scale` and mirrored into the pipeline's frame (MirrorZeroAdToRightHanded:
  /// +Y up, facing +Z): #V by 3 in the order above, and the merged faces.
  /// InvalidArgument for a pose of the wrong size.
  absl::StatusOr<Mesh> Posed(const std::vector<BoneState>& pose, float scale) const;

 private:
  struct Prop {
    std::string point;
    Vertices V;                    // prop frame, merged
  };
  ZeroAdCharacter() = default;

  ZeroAdModel body_;               // the merged body
  std::vector<Prop> props_;
  Faces faces_;                    // body's, then each prop's, into the posed vertices
  int num_vertices_ = 0;
};

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_DATA_ZERO_AD_CHARACTER_H_
