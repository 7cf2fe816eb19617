# Procedural characters and the data set generator (poses meshes with the LibTorch
# kinematics, so it is built with torch).
add_library(posetransfer_synth
  character.cc
  dataset_writer.cc
  isosurface.cc
  pose_mesh.cc
  poses.cc
  rest_skeleton.cc
  shape_field.cc)
target_include_directories(posetransfer_synth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_synth
  PUBLIC posetransfer_geometry posetransfer_skeleton posetransfer_codec posetransfer_data
         posetransfer_kinematics
  PRIVATE meshoptimizer::meshoptimizer nlohmann_json::nlohmann_json absl::str_format)
