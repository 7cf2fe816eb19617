add_executable(posetransfer-meshtool meshtool.cc)
target_link_libraries(posetransfer-meshtool PRIVATE posetransfer_codec posetransfer_geometry
  absl::strings absl::str_format)
