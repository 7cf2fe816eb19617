add_library(posetransfer_geometry
  canonical_frame.cc
  kd_tree.cc
  mesh.cc
  pose_metrics.cc
  surface_samples.cc
  unique_edges.cc
  vertex_normals.cc)
target_include_directories(posetransfer_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_geometry
  PUBLIC Eigen3::Eigen absl::status absl::statusor
  PRIVATE absl::strings)
