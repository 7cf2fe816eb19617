# The checks of a client's rig, also made by the server's (torch-free) request decoding.
add_library(posetransfer_given_rig given_rig.cc)
target_include_directories(posetransfer_given_rig PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_given_rig
  PUBLIC posetransfer_data absl::status
  PRIVATE absl::strings)
if(NOT POSETRANSFER_WITH_TORCH)
  return()
endif()

add_library(posetransfer_inference pose_transfer_runner.cc)
target_include_directories(posetransfer_inference PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_inference
  PUBLIC posetransfer_geometry posetransfer_data posetransfer_model posetransfer_given_rig
    absl::status absl::statusor
  PRIVATE posetransfer_common torch absl::strings)
