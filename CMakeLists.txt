cmake_minimum_required(VERSION 3.25)
project(trj VERSION 0.1.0 LANGUAGES CXX)

# trj: motion transfer onto unrigged meshes with Temporal Residual Jacobians.
# Two libraries keep LibTorch out of the geometry:
#   trj_base  core, geometry, io, body, render, config  (Eigen only, fast to compile)
#   trj_ml    nn, train, retarget, eval, dist                (LibTorch, precompiled header)
# Sources are globbed per folder so that adding a file never needs a CMake edit.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(TRJ_BUILD_TESTS "Build the test suite" ON)
option(TRJ_BUILD_BENCHMARKS "Build the Google Benchmarks" ON)
# AddressSanitizer + UndefinedBehaviorSanitizer on every target (scripts/sanitize.sh,
# docs/sanitizers.md); any UB report is fatal.
option(TRJ_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(TRJ_SANITIZE)
  set(_san -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_compile_options(${_san})
  add_link_options(${_san})
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(third_party/Dependencies.cmake)

set(TRJ_WARNINGS -Wall -Wextra -Wno-unused-parameter)

# ---- trj_base: everything that does not need LibTorch -------------------------
set(TRJ_BASE_DIRS core geometry io body data render config)
set(TRJ_BASE_SOURCES)
foreach(dir ${TRJ_BASE_DIRS})
  file(GLOB_RECURSE _s CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/trj/${dir}/*.cpp)
  list(APPEND TRJ_BASE_SOURCES ${_s})
endforeach()
add_library(trj_base STATIC ${TRJ_BASE_SOURCES})
target_include_directories(trj_base PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_compile_options(trj_base PRIVATE ${TRJ_WARNINGS})
target_compile_definitions(trj_base PUBLIC TRJ_VERSION="${PROJECT_VERSION}"
                                          TRJ_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(trj_base PUBLIC trj::eigen trj::json trj::spdlog
                               PRIVATE trj::tinyobj trj::zip trj::stb trj::spectra trj::assimp Threads::Threads)
set_target_properties(trj_base PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---- trj_ml: the networks, training, retargeting, evaluation ------------------
set(TRJ_ML_DIRS nn train retarget eval dist)
set(TRJ_ML_SOURCES)
foreach(dir ${TRJ_ML_DIRS})
  file(GLOB_RECURSE _s CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/trj/${dir}/*.cpp)
  list(APPEND TRJ_ML_SOURCES ${_s})
endforeach()
add_library(trj_ml STATIC ${TRJ_ML_SOURCES} ${CMAKE_SOURCE_DIR}/src/trj/torch_pch.cpp)
target_link_libraries(trj_ml PUBLIC trj_base trj::torch)
target_compile_options(trj_ml PRIVATE ${TRJ_WARNINGS})
target_precompile_headers(trj_ml PRIVATE ${CMAKE_SOURCE_DIR}/src/trj/torch_pch.hpp)
# Sources of trj_ml that do not use LibTorch compile without the precompiled
# header: force-including it costs about ten seconds per file.
set_source_files_properties(
  ${CMAKE_SOURCE_DIR}/src/trj/eval/metrics.cpp ${CMAKE_SOURCE_DIR}/src/trj/eval/tables.cpp
  ${CMAKE_SOURCE_DIR}/src/trj/eval/experiment.cpp ${CMAKE_SOURCE_DIR}/src/trj/eval/study.cpp
  ${CMAKE_SOURCE_DIR}/src/trj/retarget/target_mesh.cpp
  ${CMAKE_SOURCE_DIR}/src/trj/retarget/motion_source.cpp
  PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

# ---- the CLI ------------------------------------------------------------------
file(GLOB TRJ_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/trj/*.cpp)
add_executable(trj ${TRJ_APP_SOURCES})
target_link_libraries(trj PRIVATE trj_ml trj::cli11)
target_compile_options(trj PRIVATE ${TRJ_WARNINGS})
# The CLI's files include no LibTorch header (they call the libraries through
# torch-free headers), so they need no precompiled header.

if(TRJ_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TRJ_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
add_subdirectory(fuzz)  # the libFuzzer harnesses, with -DTRJ_BUILD_FUZZERS=ON and clang (scripts/fuzz.sh)
