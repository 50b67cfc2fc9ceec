# libFuzzer harnesses for every reader of outside input (docs/fuzzing.md).
#
# Its own build folder, with clang (libFuzzer is clang's); scripts/fuzz.sh configures
# and runs it:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DTRJ_BUILD_FUZZERS=ON \
#     -DTRJ_BUILD_TESTS=OFF -DTRJ_BUILD_BENCHMARKS=OFF
#   cmake --build build-fuzz --target trj_fuzzers
# trj_base (and the few trj_ml files the config and checkpoint harnesses need) are
# compiled with AddressSanitizer, UndefinedBehaviorSanitizer (every report fatal)
# and libFuzzer's coverage instrumentation; the harnesses link libFuzzer's main.
# Assertions stay on (Eigen's bounds checks, nlohmann's JSON_ASSERT) whatever the
# build type. The entry points themselves are in entry_points.hpp, which the gcc
# build's tests/unit/test_fuzz_regressions.cpp replays over tests/data/fuzz/.
option(TRJ_BUILD_FUZZERS "Build the libFuzzer harnesses (clang only; scripts/fuzz.sh)" OFF)
if(NOT TRJ_BUILD_FUZZERS)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TRJ_BUILD_FUZZERS needs clang (libFuzzer): configure with CC=clang-14 CXX=clang++-14")
endif()

set(TRJ_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(TRJ_FUZZ_COMPILE ${TRJ_FUZZ_SANITIZE} -fsanitize=fuzzer-no-link -O1 -g -UNDEBUG)

# The library the readers live in, instrumented. Nothing else of the top-level build
# (the CLI, trj_ml) is built by default here: it would need the same flags.
target_compile_options(trj_base PRIVATE ${TRJ_FUZZ_COMPILE})
set_target_properties(trj_ml trj PROPERTIES EXCLUDE_FROM_ALL ON)

# tinyobjloader is a compiled Debian library; its header carries the implementation,
# compiled here with the same instrumentation so that readObj's fuzzing reaches into
# it. Its symbols in the harness take precedence over the shared library's.
add_library(trj_fuzz_tinyobj OBJECT tinyobj_impl.cpp)
target_compile_options(trj_fuzz_tinyobj PRIVATE ${TRJ_FUZZ_COMPILE} -w)
target_compile_definitions(trj_fuzz_tinyobj PRIVATE TINYOBJLOADER_USE_DOUBLE)

# experiment.cpp and study.cpp hold the experiment and study configs' visit(); the
# rest of those files needs LibTorch and the trainer, dropped at link time by lld's
# --gc-sections (GNU ld keeps it: the sanitizers' metadata holds it alive there).
add_library(trj_fuzz_eval_configs OBJECT ${CMAKE_SOURCE_DIR}/src/trj/eval/experiment.cpp
                                         ${CMAKE_SOURCE_DIR}/src/trj/eval/study.cpp)
target_link_libraries(trj_fuzz_eval_configs PRIVATE trj_base trj::torch)
target_compile_options(trj_fuzz_eval_configs PRIVATE ${TRJ_FUZZ_COMPILE} -ffunction-sections -fdata-sections)

add_custom_target(trj_fuzzers)

# fuzz_<name>.cpp -> the harness fuzz_<name>.
function(trj_add_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp ${ARGN})
  target_link_libraries(fuzz_${name} PRIVATE trj_base)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE ${TRJ_FUZZ_COMPILE} ${TRJ_WARNINGS})
  target_link_options(fuzz_${name} PRIVATE ${TRJ_FUZZ_SANITIZE} -fsanitize=fuzzer)
  add_dependencies(trj_fuzzers fuzz_${name})
endfunction()

trj_add_fuzzer(obj $<TARGET_OBJECTS:trj_fuzz_tinyobj>)
trj_add_fuzzer(npy)
trj_add_fuzzer(npz)
trj_add_fuzzer(zip)
trj_add_fuzzer(body_model)
trj_add_fuzzer(dmpl)
trj_add_fuzzer(amass)
trj_add_fuzzer(bvh)
trj_add_fuzzer(joint_map)
trj_add_fuzzer(pc2)
trj_add_fuzzer(dataset)
trj_add_fuzzer(mesh)
trj_add_fuzzer(config $<TARGET_OBJECTS:trj_fuzz_eval_configs>)
target_compile_definitions(fuzz_config PRIVATE TRJ_FUZZ_EVAL_CONFIGS)
target_link_options(fuzz_config PRIVATE -fuse-ld=lld-14 -Wl,--gc-sections)

# The seed corpora (build-fuzz/corpus/<reader>/seed-*), from the tests' generators.
add_executable(trj_fuzz_make_corpus make_corpus.cpp $<TARGET_OBJECTS:trj_fuzz_eval_configs>)
target_link_libraries(trj_fuzz_make_corpus PRIVATE trj_base trj::assimp)  # assimp writes the mesh seeds
target_include_directories(trj_fuzz_make_corpus PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(trj_fuzz_make_corpus PRIVATE TRJ_FUZZ_EVAL_CONFIGS)
target_compile_options(trj_fuzz_make_corpus PRIVATE ${TRJ_FUZZ_COMPILE} ${TRJ_WARNINGS})
target_link_options(trj_fuzz_make_corpus PRIVATE ${TRJ_FUZZ_SANITIZE} -fuse-ld=lld-14 -Wl,--gc-sections)
add_dependencies(trj_fuzzers trj_fuzz_make_corpus)

# The checkpoint harness needs LibTorch (Debian's, not instrumented) and the model:
# trj_ml's nn/ and train/checkpoint.cpp, compiled here with the fuzzing flags and a
# precompiled header of their own; lld drops what checkpoint loading does not reach.
# Not part of trj_fuzzers: scripts/fuzz.sh builds it separately (a few minutes).
file(GLOB TRJ_FUZZ_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/trj/nn/*.cpp)
add_library(trj_fuzz_checkpoint_objects OBJECT ${TRJ_FUZZ_NN_SOURCES} ${CMAKE_SOURCE_DIR}/src/trj/train/checkpoint.cpp)
target_link_libraries(trj_fuzz_checkpoint_objects PRIVATE trj_base trj::torch)
target_compile_options(trj_fuzz_checkpoint_objects PRIVATE ${TRJ_FUZZ_COMPILE} -ffunction-sections -fdata-sections)
target_precompile_headers(trj_fuzz_checkpoint_objects PRIVATE ${CMAKE_SOURCE_DIR}/src/trj/torch_pch.hpp)
# source -> target: the two harnesses and the seed generator.
foreach(pair fuzz_checkpoint.cpp:fuzz_checkpoint fuzz_checkpoint_meta.cpp:fuzz_checkpoint_meta
             make_checkpoint_corpus.cpp:trj_fuzz_make_checkpoint_corpus)
  string(REPLACE ":" ";" pair ${pair})
  list(GET pair 0 source)
  list(GET pair 1 t)
  add_executable(${t} ${source} $<TARGET_OBJECTS:trj_fuzz_checkpoint_objects>)
  target_link_libraries(${t} PRIVATE trj_base trj::torch)
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${t} PRIVATE ${TRJ_FUZZ_COMPILE} ${TRJ_WARNINGS})
  target_precompile_headers(${t} REUSE_FROM trj_fuzz_checkpoint_objects)
  if(t MATCHES "^fuzz_")
    target_link_options(${t} PRIVATE ${TRJ_FUZZ_SANITIZE} -fsanitize=fuzzer -fuse-ld=lld-14 -Wl,--gc-sections)
  else()
    target_link_options(${t} PRIVATE ${TRJ_FUZZ_SANITIZE} -fuse-ld=lld-14 -Wl,--gc-sections)
  endif()
endforeach()
add_custom_target(trj_fuzzers_checkpoint DEPENDS fuzz_checkpoint fuzz_checkpoint_meta trj_fuzz_make_checkpoint_corpus)
