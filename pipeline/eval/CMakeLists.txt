# Benchmark scoring (the oracle runs the LibTorch kinematics).
add_library(posetransfer_eval evaluate.cc oracle_transfer.cc pair_list.cc triplet_variants.cc)
target_include_directories(posetransfer_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_eval
  PUBLIC posetransfer_data posetransfer_skeleton posetransfer_geometry
  PRIVATE posetransfer_kinematics nlohmann_json::nlohmann_json absl::strings)
