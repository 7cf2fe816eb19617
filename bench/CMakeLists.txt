find_package(benchmark REQUIRED CONFIG)
add_executable(transfer_benchmark transfer_benchmark.cc)
target_compile_definitions(transfer_benchmark PRIVATE POSETRANSFER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(transfer_benchmark PRIVATE posetransfer_inference posetransfer_codec
  benchmark::benchmark)
