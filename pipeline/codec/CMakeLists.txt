# The only library that includes Draco.
add_library(posetransfer_codec draco_codec.cc mesh_file.cc obj_io.cc ply_io.cc)
target_include_directories(posetransfer_codec PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_codec
  PUBLIC posetransfer_geometry posetransfer_common absl::status absl::statusor
  PRIVATE draco::draco absl::strings)
