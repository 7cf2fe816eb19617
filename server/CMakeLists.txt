# Request decoding and the absl -> gRPC status conversion: no LibTorch, no model.
add_library(posetransfer_server_requests request_decoding.cc status_conversion.cc)
target_include_directories(posetransfer_server_requests PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_server_requests
  PUBLIC posetransfer_proto posetransfer_geometry posetransfer_data gRPC::grpc++ absl::status
    absl::statusor
  PRIVATE posetransfer_codec posetransfer_given_rig posetransfer_common absl::strings)
if(NOT POSETRANSFER_WITH_TORCH)
  return()
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

# Everything but the gRPC service builds without gRPC headers; LibTorch stays behind the
# runner's torch-free interface.
add_library(posetransfer_server_core
  analysis_cache.cc metrics.cc metrics_http.cc model_manager.cc model_source.cc
  version_policy.cc work_queue.cc)
target_include_directories(posetransfer_server_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_server_core
  PUBLIC posetransfer_inference absl::status absl::statusor absl::synchronization absl::time
  PRIVATE posetransfer_common nlohmann_json::nlohmann_json PkgConfig::HTTPLIB absl::strings)

add_library(posetransfer_server
  pose_transfer_server.cc pose_transfer_service.cc request_handler.cc token_authenticator.cc
  transport_security.cc)
target_include_directories(posetransfer_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_server
  PUBLIC posetransfer_server_core posetransfer_server_requests posetransfer_proto gRPC::grpc++
  PRIVATE posetransfer_codec posetransfer_common gRPC::grpc++_reflection absl::strings absl::str_format)

add_executable(posetransfer-server server_main.cc)
target_link_libraries(posetransfer-server PRIVATE posetransfer_server absl::flags
  absl::flags_parse)
