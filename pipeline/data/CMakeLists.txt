add_library(posetransfer_data mesh_record.cc zero_ad_biped.cc zero_ad_character.cc)
target_include_directories(posetransfer_data PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_data
  PUBLIC posetransfer_codec absl::status absl::statusor
  PRIVATE nlohmann_json::nlohmann_json absl::strings absl::flat_hash_map)
