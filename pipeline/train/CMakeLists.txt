add_library(posetransfer_train losses.cc trainer.cc training_set.cc)
target_include_directories(posetransfer_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_train
  PUBLIC posetransfer_model posetransfer_data torch absl::status absl::statusor
  PRIVATE posetransfer_codec posetransfer_eval posetransfer_inference posetransfer_render posetransfer_common
          nlohmann_json::nlohmann_json absl::strings absl::str_format)
