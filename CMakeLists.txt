cmake_minimum_required(VERSION 3.25)
project(posetransfer VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Sanitize: ASan + UBSan for the torch-free libraries and tests (scripts/test.sh --sanitize).
# With clang, fuzzer-no-link adds libFuzzer's coverage feedback to every library the
# fuzz targets call (they link -fsanitize=fuzzer themselves).
set(_sanitizers "address,undefined")
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(_sanitizers "address,undefined,fuzzer-no-link")
endif()
set(CMAKE_CXX_FLAGS_SANITIZE
    "-O1 -g -fno-omit-frame-pointer -fsanitize=${_sanitizers} -fno-sanitize-recover=undefined"
    CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
string(TOLOWER "${CMAKE_BUILD_TYPE}" _build_type)
set(POSETRANSFER_SANITIZE OFF)
if(_build_type STREQUAL "sanitize")
  set(POSETRANSFER_SANITIZE ON)
endif()

# LibTorch is the slow part of the build; the sanitizer build leaves it out.
option(POSETRANSFER_WITH_TORCH "Build the LibTorch parts (kinematics, model, trainer, server)"
       ON)
if(POSETRANSFER_SANITIZE)
  set(POSETRANSFER_WITH_TORCH OFF)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()
find_program(MOLD_PROGRAM mold)
if(MOLD_PROGRAM AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_link_options(-fuse-ld=mold)
elseif(MOLD_PROGRAM AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_link_options(-fuse-ld=mold)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(absl REQUIRED CONFIG)
find_package(draco REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(meshoptimizer REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC 1.51 REQUIRED CONFIG)
if(POSETRANSFER_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

enable_testing()
find_package(GTest REQUIRED CONFIG)
include(GoogleTest)

# libFuzzer targets need clang's -fsanitize=fuzzer.
set(POSETRANSFER_FUZZ OFF)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(POSETRANSFER_FUZZ ON)
endif()

add_subdirectory(pipeline)
add_subdirectory(proto)
add_subdirectory(server)  # its request decoding is torch-free (fuzzed in the sanitizer build)
if(POSETRANSFER_WITH_TORCH)
  add_subdirectory(client)
  add_subdirectory(bench)
endif()
add_subdirectory(tools)
add_subdirectory(tests)
