add_library(posetransfer_skeleton kinematic_tree.cc standard_trees.cc)
target_include_directories(posetransfer_skeleton PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_skeleton
  PUBLIC absl::status absl::statusor
  PRIVATE absl::strings)
