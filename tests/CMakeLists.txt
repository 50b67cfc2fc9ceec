# One executable per test file. Folder decides what it links and its label:
#   unit/  trj_base only (no LibTorch)      label unit
#   ml/    trj_ml (LibTorch, shared PCH)    label ml
#   cli/   runs the trj binary               label cli
# A file whose name ends in _slow.cpp also gets the label "slow", so
# `ctest -LE slow` runs the quick suite.
find_package(GTest REQUIRED)
include(GoogleTest)

# trj_<label>_tests builds one label's executables alone (scripts/sanitize.sh builds
# trj_unit_tests, which needs no LibTorch code).
function(trj_add_tests folder lib label)
  file(GLOB _files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_custom_target(trj_${label}_tests)
  foreach(f ${_files})
    get_filename_component(name ${f} NAME_WE)
    add_executable(${name} ${f})
    add_dependencies(trj_${label}_tests ${name})
    target_link_libraries(${name} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE
      TRJ_BINARY="$<TARGET_FILE:trj>"
      TRJ_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
    if("${lib}" STREQUAL "trj_ml")
      target_precompile_headers(${name} REUSE_FROM trj_ml)
    endif()
    if(name MATCHES "_slow$")
      # Slow files run as one ctest test each, so that their two labels can be set
      # directly (gtest_discover_tests loses ";" inside a property value).
      add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
      set_tests_properties(${name} PROPERTIES LABELS "${label};slow" TIMEOUT 1800)
    else()
      gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
        PROPERTIES LABELS ${label} TIMEOUT 900)
    endif()
    if("${label}" STREQUAL "cli")
      add_dependencies(${name} trj)
    endif()
  endforeach()
endfunction()

trj_add_tests(unit trj_base unit)
trj_add_tests(ml trj_ml ml)
trj_add_tests(cli trj_base cli)

# The glTF writer's independent check (support/gltf.hpp) reads the files back with
# tinygltf: libtinygltf-dev, which Debian ships as a compiled shared library, so no
# test defines TINYGLTF_IMPLEMENTATION.
find_package(TinyGLTF REQUIRED)
foreach(t test_gltf test_cli_retarget_slow)
  target_link_libraries(${t} PRIVATE TinyGLTF::TinyGLTF)
endforeach()

# The mesh import tests write their files with assimp's exporters.
foreach(t test_mesh_import test_cli_mesh_formats)
  target_link_libraries(${t} PRIVATE trj::assimp)
endforeach()

# The one-way layers of src/trj (core < config, geometry < io < body < nn, render,
# data < train < retarget < eval), checked over the #include lines, and a check that
# the checker itself fails on trees that break them.
add_test(NAME check_layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.sh)
add_test(NAME check_layers_selftest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers_selftest.sh)
set_tests_properties(check_layers check_layers_selftest PROPERTIES LABELS unit TIMEOUT 60)
