add_library(posetransfer_render plot.cc rasterizer.cc)
target_include_directories(posetransfer_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_render
  PUBLIC posetransfer_geometry absl::status
  PRIVATE PNG::PNG absl::strings)
