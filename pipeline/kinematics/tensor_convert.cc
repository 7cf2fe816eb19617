#include "pipeline/kinematics/tensor_convert.h"

namespace posetransfer::pipeline {

at::Tensor RotationsToTensor(const std::vector<Eigen::Matrix3d>& rotations) {
  at::Tensor out = at::empty({1, static_cast<int64_t>(rotations.size()), 3, 3}, at::kDouble);
  auto a = out.accessor<double, 4>();
  for (size_t j = 0; j < rotations.size(); ++j) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) a[0][j][r][c] = rotations[j](r, c);
    }
  }
  return out;
}

RowMatrixXd TensorToMatrix(const at::Tensor& t) {
  const at::Tensor d = t.to(at::kDouble).contiguous().view({-1, t.size(-1)});
  return Eigen::Map<const RowMatrixXd>(d.data_ptr<double>(), d.size(0), d.size(1));
}

}  // namespace posetransfer::pipeline
