find_package(OpenSSL REQUIRED)
add_library(posetransfer_common cpu_count.cc file_io.cc file_lock.cc gradient_spike_guard.cc heap_tuning.cc
  sha256.cc)
target_include_directories(posetransfer_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_common PUBLIC absl::status absl::statusor absl::strings
  PRIVATE OpenSSL::Crypto)
