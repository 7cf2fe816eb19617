# The command-line client: gRPC + the codec, no LibTorch.
add_executable(posetransfer cli_main.cc)
target_link_libraries(posetransfer PRIVATE posetransfer_proto posetransfer_codec posetransfer_common
  posetransfer_geometry posetransfer_render
  gRPC::grpc++ absl::flags absl::flags_parse absl::strings)
