add_library(posetransfer_train gradient_all_reduce.cc losses.cc trainer.cc training_set.cc)
# c10d's Gloo process group is compiled into Debian's libtorch; its header needs these.
set_source_files_properties(gradient_all_reduce.cc PROPERTIES
  COMPILE_DEFINITIONS "USE_C10D_GLOO;USE_DISTRIBUTED")
target_include_directories(posetransfer_train PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_train
  PUBLIC posetransfer_model posetransfer_data torch absl::status absl::statusor
  PRIVATE posetransfer_codec posetransfer_eval posetransfer_inference posetransfer_render posetransfer_common
          nlohmann_json::nlohmann_json absl::strings absl::str_format absl::flat_hash_set)
