add_library(posetransfer_kinematics
  forward_kinematics.cc
  inverse_kinematics.cc
  linear_blend_skinning.cc
  rotation.cc
  tensor_convert.cc
  tree_levels.cc
  twist_references.cc)
target_include_directories(posetransfer_kinematics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_kinematics PUBLIC posetransfer_skeleton torch Eigen3::Eigen
  PRIVATE absl::strings)
