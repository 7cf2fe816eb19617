add_executable(posetransfer-meshtool meshtool.cc)
target_link_libraries(posetransfer-meshtool PRIVATE posetransfer_codec posetransfer_geometry posetransfer_render
  absl::strings)

if(POSETRANSFER_WITH_TORCH)
  add_executable(posetransfer-synth synth_main.cc)
  target_link_libraries(posetransfer-synth PRIVATE posetransfer_synth posetransfer_render
    absl::flags absl::flags_parse absl::str_format)
  add_executable(posetransfer-eval eval_main.cc)
  target_link_libraries(posetransfer-eval PRIVATE posetransfer_eval posetransfer_inference posetransfer_render
    posetransfer_codec nlohmann_json::nlohmann_json absl::flags absl::flags_parse
    absl::str_format)
endif()

if(POSETRANSFER_WITH_TORCH)
  add_executable(posetransfer-train train_main.cc)
  target_link_libraries(posetransfer-train PRIVATE posetransfer_train posetransfer_common
    nlohmann_json::nlohmann_json absl::flags absl::flags_parse absl::flags_reflection absl::strings)
endif()

add_executable(posetransfer-zeroad zeroad_main.cc)
target_link_libraries(posetransfer-zeroad PRIVATE posetransfer_data posetransfer_common
  absl::flags absl::flags_parse absl::strings absl::str_format)
