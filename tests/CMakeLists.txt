add_library(posetransfer_testing STATIC testing/temp_paths.cc testing/test_meshes.cc
  testing/zero_ad_files.cc)
target_include_directories(posetransfer_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(posetransfer_testing PRIVATE
  POSETRANSFER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(posetransfer_testing
  PUBLIC posetransfer_geometry posetransfer_codec GTest::gmock absl::status absl::statusor)

# One binary per pipeline module keeps start-up (torch loads ~290 libraries) rare.
function(posetransfer_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} posetransfer_testing GTest::gmock_main)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "${ARG_LABEL}")
endfunction()

posetransfer_add_test(geometry_test LABEL notorch
  SOURCES
    pipeline/geometry/canonical_frame_test.cc
    pipeline/geometry/kd_tree_test.cc
    pipeline/geometry/mesh_test.cc
    pipeline/geometry/pose_metrics_test.cc
    pipeline/geometry/surface_samples_test.cc
    pipeline/geometry/unique_edges_test.cc
    pipeline/geometry/vertex_normals_test.cc
  LIBS posetransfer_geometry posetransfer_codec)

posetransfer_add_test(common_test LABEL notorch
  SOURCES pipeline/common/cpu_count_test.cc pipeline/common/file_lock_test.cc pipeline/common/gradient_spike_guard_test.cc
  LIBS posetransfer_common)

posetransfer_add_test(skeleton_test LABEL notorch
  SOURCES pipeline/skeleton/kinematic_tree_test.cc
  LIBS posetransfer_skeleton)

posetransfer_add_test(codec_test LABEL notorch
  SOURCES
    pipeline/codec/draco_codec_test.cc
    pipeline/codec/draco_fuzz_test.cc
    pipeline/codec/gltf_scene_test.cc
    pipeline/codec/mesh_file_test.cc
    pipeline/codec/obj_io_test.cc
    pipeline/codec/ply_io_test.cc
    pipeline/codec/zero_ad_model_test.cc
  LIBS posetransfer_codec nlohmann_json::nlohmann_json)

posetransfer_add_test(data_render_test LABEL notorch
  SOURCES
    pipeline/data/mesh_record_test.cc
    pipeline/data/zero_ad_biped_test.cc
    pipeline/data/zero_ad_character_test.cc
    pipeline/render/rasterizer_test.cc
  LIBS posetransfer_data posetransfer_render)

posetransfer_add_test(zeroad_tool_test LABEL notorch
  SOURCES tools/zeroad_test.cc
  LIBS posetransfer_data)
target_compile_definitions(zeroad_tool_test PRIVATE
  POSETRANSFER_ZEROAD_BINARY="$<TARGET_FILE:posetransfer-zeroad>")
add_dependencies(zeroad_tool_test posetransfer-zeroad)

if(POSETRANSFER_WITH_TORCH)
  add_library(posetransfer_testing_torch STATIC testing/random_poses.cc)
  target_link_libraries(posetransfer_testing_torch PUBLIC posetransfer_kinematics)
  posetransfer_add_test(kinematics_test LABEL torch
    SOURCES
      pipeline/kinematics/inverse_kinematics_test.cc
      pipeline/kinematics/linear_blend_skinning_test.cc
      pipeline/kinematics/rotation_test.cc
      pipeline/kinematics/twist_references_test.cc
    LIBS posetransfer_kinematics posetransfer_testing_torch)
  posetransfer_add_test(synth_test LABEL torch
    SOURCES
      pipeline/eval/evaluate_test.cc
      pipeline/eval/oracle_transfer_test.cc
      pipeline/eval/triplet_variants_test.cc
      pipeline/synth/character_test.cc
      pipeline/synth/isosurface_test.cc
      pipeline/synth/poses_test.cc
    LIBS posetransfer_synth posetransfer_eval)
  add_library(posetransfer_testing_models STATIC testing/test_models.cc)
  target_link_libraries(posetransfer_testing_models PUBLIC posetransfer_model absl::statusor)
  posetransfer_add_test(server_test LABEL torch
    SOURCES
      server/pose_transfer_server_test.cc
      server/security_test.cc
      server/server_parts_test.cc
      server/version_policy_test.cc
    LIBS posetransfer_server posetransfer_codec posetransfer_testing_models PkgConfig::HTTPLIB)
  target_compile_definitions(server_test PRIVATE POSETRANSFER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  posetransfer_add_test(server_soak_test LABEL "torch;soak"
    SOURCES server/soak_test.cc
    LIBS posetransfer_server posetransfer_codec posetransfer_testing_models)
  # An independent client (Node.js grpc-js + Google's draco3d) against the server
  # binary serving the shipped models.
  posetransfer_add_test(client_test LABEL torch
    SOURCES
      client/bvh_writer_test.cc
      client/pose_sources_test.cc
      client/progress_bar_test.cc
      client/response_conversion_test.cc
      client/rig_file_test.cc
      client/weights_file_test.cc
    LIBS posetransfer_client)
  # npm packages of the independent Node.js clients, installed once for the tests below.
  add_test(NAME node_packages
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node/install_packages.sh ${CMAKE_BINARY_DIR}/node)
  set_tests_properties(node_packages PROPERTIES LABELS "torch;interop" TIMEOUT 600
    FIXTURES_SETUP node_packages)
  add_test(NAME node_interop
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/node/run_interop_test.sh
            $<TARGET_FILE:posetransfer-server> ${PROJECT_SOURCE_DIR}/models
            ${CMAKE_BINARY_DIR}/node)
  set_tests_properties(node_interop PROPERTIES LABELS "torch;interop" TIMEOUT 600
    FIXTURES_REQUIRED node_packages)
  # The CLI end to end against the server binary on the shipped models.
  add_test(NAME cli_end_to_end
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/client/cli_test.sh $<TARGET_FILE_DIR:posetransfer>
            ${PROJECT_SOURCE_DIR}/models ${PROJECT_SOURCE_DIR}/samples
            ${CMAKE_BINARY_DIR}/cli_test ${CMAKE_BINARY_DIR}/node/node_modules)
  set_tests_properties(cli_end_to_end PROPERTIES LABELS "torch;interop" TIMEOUT 600
    FIXTURES_REQUIRED node_packages)
  # The compose file and Kubernetes manifests against the Dockerfile and the server.
  add_test(NAME deploy_manifests
    COMMAND ${CMAKE_COMMAND} -E env ROOT=${PROJECT_SOURCE_DIR}
            NODE_PATH=${CMAKE_BINARY_DIR}/node/node_modules
            node --test ${CMAKE_CURRENT_SOURCE_DIR}/node/deploy_manifests.test.js)
  set_tests_properties(deploy_manifests PROPERTIES LABELS "interop" TIMEOUT 120
    FIXTURES_REQUIRED node_packages)
  posetransfer_add_test(model_test LABEL torch
    SOURCES pipeline/model/model_test.cc pipeline/model/joint_placement_test.cc
            pipeline/model/bone_side_check_test.cc
            pipeline/model/facing_vote_test.cc pipeline/model/facing_report_test.cc
            pipeline/model/facing_overlay_test.cc pipeline/model/keypoint_crops_test.cc
            testing/seeded_torch.cc testing/unseen_characters.cc
    LIBS posetransfer_train posetransfer_model posetransfer_inference posetransfer_synth
         posetransfer_eval posetransfer_codec)
  target_compile_definitions(model_test PRIVATE
    POSETRANSFER_TRAIN_BINARY="$<TARGET_FILE:posetransfer-train>"
    POSETRANSFER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(model_test posetransfer-train)
endif()

if(POSETRANSFER_FUZZ)
  add_executable(draco_decode_fuzzer fuzz/draco_decode_fuzzer.cc)
  target_compile_options(draco_decode_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_options(draco_decode_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_libraries(draco_decode_fuzzer PRIVATE posetransfer_codec)
  # A bounded, seeded run from the committed seeds; new inputs go to a scratch corpus in
  # the build tree, crashes to fuzz-artifacts/.
  set(_scratch "${CMAKE_CURRENT_BINARY_DIR}/fuzz-corpus")
  file(MAKE_DIRECTORY "${_scratch}" "${CMAKE_CURRENT_BINARY_DIR}/fuzz-artifacts")
  add_test(NAME draco_decode_fuzz
    COMMAND draco_decode_fuzzer -seed=1 -max_total_time=30 -rss_limit_mb=2048
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz-artifacts/
            "${_scratch}" "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/draco_decode")
  set_tests_properties(draco_decode_fuzz PROPERTIES LABELS "notorch;fuzz")

  add_executable(request_fuzzer fuzz/request_fuzzer.cc)
  target_compile_options(request_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_options(request_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_libraries(request_fuzzer PRIVATE posetransfer_server_requests posetransfer_skeleton)
  file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/fuzz-corpus-request")
  add_test(NAME request_fuzz
    COMMAND request_fuzzer -seed=1 -max_total_time=30 -rss_limit_mb=2048
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz-artifacts/
            "${CMAKE_CURRENT_BINARY_DIR}/fuzz-corpus-request"
            "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/request")
  set_tests_properties(request_fuzz PROPERTIES LABELS "notorch;fuzz")
endif()
