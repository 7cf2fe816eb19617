# The command-line client: gRPC + the codec, no LibTorch.
# Files and formats without gRPC (unit-tested on their own).
add_library(posetransfer_client_files STATIC bvh_writer.cc progress_bar.cc rig_file.cc weights_file.cc)
target_include_directories(posetransfer_client_files PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_client_files PUBLIC posetransfer_codec posetransfer_common
  Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format
  PRIVATE nlohmann_json::nlohmann_json)

add_library(posetransfer_client STATIC analyze_command.cc cli_options.cc input_mesh.cc motion_command.cc
  pose_sources.cc response_conversion.cc result_writer.cc server_commands.cc
  server_connection.cc transfer_command.cc)
target_link_libraries(posetransfer_client PUBLIC posetransfer_client_files posetransfer_proto
  posetransfer_codec posetransfer_geometry posetransfer_render gRPC::grpc++)

add_executable(posetransfer cli_main.cc)
target_link_libraries(posetransfer PRIVATE posetransfer_client absl::flags absl::flags_parse
  absl::flags_reflection absl::strings)
