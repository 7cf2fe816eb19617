// Eigen <-> LibTorch conversions (double precision, CPU, copies) for code that feeds
// Eigen data through the kinematics and the networks.
#ifndef POSETRANSFER_PIPELINE_KINEMATICS_TENSOR_CONVERT_H_
#define POSETRANSFER_PIPELINE_KINEMATICS_TENSOR_CONVERT_H_

#include <vector>

#include <ATen/ATen.h>
#include <Eigen/Core>

namespace posetransfer::pipeline {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Any row-major or column-major matrix (R by C) -> double tensor (R, C).
template <typename Derived>
at::Tensor MatrixToTensor(const Eigen::MatrixBase<Derived>& m) {
  const RowMatrixXd d = m.template cast<double>();
  return at::from_blob(const_cast<double*>(d.data()), {d.rows(), d.cols()}, at::kDouble).clone();
}

/// K by 3 joints -> (1, K, 3).
template <typename Derived>
at::Tensor JointsToTensor(const Eigen::MatrixBase<Derived>& joints) {
  return MatrixToTensor(joints).unsqueeze(0);
}

/// K rotations -> (1, K, 3, 3).
at::Tensor RotationsToTensor(const std::vector<Eigen::Matrix3d>& rotations);

/// (..., C) tensor with R rows after flattening the leading dims -> R by C double matrix.
RowMatrixXd TensorToMatrix(const at::Tensor& t);

}  // namespace posetransfer::pipeline

#endif  // POSETRANSFER_PIPELINE_KINEMATICS_TENSOR_CONVERT_H_
