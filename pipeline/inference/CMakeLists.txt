add_library(posetransfer_inference pose_transfer_runner.cc)
target_include_directories(posetransfer_inference PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_inference
  PUBLIC posetransfer_geometry posetransfer_data posetransfer_model absl::status absl::statusor
  PRIVATE posetransfer_common torch absl::strings)
