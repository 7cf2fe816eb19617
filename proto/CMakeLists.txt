# Generated C++ for the service API, google.rpc error details and grpc.health.v1.
# protobuf_generate names outputs relative to this directory, so the .proto files and
# this file live together.
add_library(posetransfer_proto
  posetransfer/v1/posetransfer.proto
  google/rpc/status.proto
  google/rpc/error_details.proto
  grpc/health/v1/health.proto)
target_include_directories(posetransfer_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(posetransfer_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
protobuf_generate(TARGET posetransfer_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET posetransfer_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
# Generated code is not ours to warn about.
target_compile_options(posetransfer_proto PRIVATE -w)
