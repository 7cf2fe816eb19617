add_library(posetransfer_model bone_side_check.cc facing_overlay.cc joint_placement.cc model_repository.cc pose_transfer_net.cc
  surface_fit.cc transfer.cc)
target_include_directories(posetransfer_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_model
  PUBLIC posetransfer_kinematics posetransfer_skeleton torch absl::status absl::statusor
  PRIVATE posetransfer_common posetransfer_geometry nlohmann_json::nlohmann_json absl::strings)
