# The only library that includes Draco (and tinygltf).
add_library(posetransfer_codec draco_codec.cc gltf_scene.cc mesh_file.cc obj_io.cc ply_io.cc
  zero_ad_model.cc
  tiny_gltf_implementation.cc)
target_compile_definitions(posetransfer_codec PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
  TINYGLTF_NO_EXTERNAL_IMAGE)
target_include_directories(posetransfer_codec PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posetransfer_codec
  PUBLIC posetransfer_geometry posetransfer_common absl::status absl::statusor
  PRIVATE draco::draco nlohmann_json::nlohmann_json absl::strings)
