cmake_minimum_required(VERSION 3.25)
project(handbench VERSION 0.1.0 LANGUAGES C CXX)

# ---------------------------------------------------------------------------
# Build settings
# ---------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HB_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(HB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HB_BUILD_BENCHMARKS "Build the Google Benchmark programs in experiments/bench" ON)

set(HB_SANITIZE "" CACHE STRING
    "Sanitizers for every target, as -fsanitize takes them (e.g. address,undefined); empty = none")
option(HB_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
set(HB_TESTS_MATCHING "" CACHE STRING
    "Build only the tests whose path under tests/ matches this regex (empty = all)")

set(HB_WARNINGS -Wall -Wextra)
if(HB_WERROR)
  list(APPEND HB_WARNINGS -Werror)
endif()

# Sanitizers and fuzzing instrument everything we compile (docs/reliability.md);
# the Debian libraries we link are not instrumented. A sanitizer finding aborts
# (no recovery), so a test that triggers one fails.
if(HB_SANITIZE)
  add_compile_options(-fsanitize=${HB_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${HB_SANITIZE})
endif()
if(HB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HB_FUZZ=ON needs clang (libFuzzer): configure with "
                        "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(HandbenchDependencies)
include(HandbenchVersion)

# ---------------------------------------------------------------------------
# Libraries: one per top-level folder, linking only downward (docs/architecture.md s.1).
# Sources are globbed per folder so that adding a file needs no CMake edit.
# ---------------------------------------------------------------------------
function(hb_library name)
  cmake_parse_arguments(ARG "" "" "DIRS;LINKS" ${ARGN})
  set(srcs)
  foreach(dir IN LISTS ARG_DIRS)
    file(GLOB dir_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cc")
    list(APPEND srcs ${dir_srcs})
  endforeach()
  list(FILTER srcs EXCLUDE REGEX "/main\\.cc$")
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
    target_compile_options(${name} PRIVATE ${HB_WARNINGS})
    target_link_libraries(${name} ${ARG_LINKS})
  else()
    # A folder without sources yet (headers only): an interface library.
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}")
    list(REMOVE_ITEM ARG_LINKS PUBLIC PRIVATE)
    target_link_libraries(${name} INTERFACE ${ARG_LINKS})
  endif()
endfunction()

hb_library(hb_core DIRS core core/calibration
  LINKS PUBLIC Eigen3::Eigen Ceres::ceres mrcal::mrcal mujoco::mujoco hdf5::hdf5
        opencv_core opencv_imgproc opencv_calib3d opencv_aruco opencv_imgcodecs opencv_videoio
        PRIVATE tomlplusplus::tomlplusplus hb_version)
hb_library(hb_detectors DIRS detectors
  LINKS PUBLIC hb_core opencv_dnn PRIVATE nlohmann_json::nlohmann_json simdjson::simdjson hdf5::hdf5)
hb_library(hb_methods DIRS methods LINKS PUBLIC hb_core Ceres::ceres)
hb_library(hb_synthetic DIRS synthetic
  LINKS PUBLIC hb_core OpenGL::EGL)
hb_library(hb_results DIRS results
  LINKS PUBLIC hb_core hdf5::hdf5 hdf5::hdf5_cpp Boost::headers PRIVATE PkgConfig::CAIRO)
hb_library(hb_experiments DIRS experiments
  LINKS PUBLIC hb_core hb_detectors hb_methods hb_synthetic hb_results yaml-cpp
        PRIVATE CLI11::CLI11 hb_version)

target_sources(hb_experiments PRIVATE "${HB_QUICKSTART_CC}")

# Paths compiled into the CLI: the shipped models are found from any directory.
# Only the two files that use it get the definition, so that the other objects
# do not depend on where the checkout is (ccache then shares them between
# checkouts, e.g. git worktrees).
set_source_files_properties(experiments/experiment.cc experiments/run_commands.cc
  PROPERTIES COMPILE_DEFINITIONS HB_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_executable(handbench experiments/main.cc)
target_compile_options(handbench PRIVATE ${HB_WARNINGS})
target_link_libraries(handbench PRIVATE hb_experiments)

# ---------------------------------------------------------------------------
# Tests: one executable per tests/<folder>/<name>_test.cc, ctest name
# "<folder>/<name>_test" (docs/style.md).
# ---------------------------------------------------------------------------
if(HB_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  add_library(hb_test_main STATIC tests/test_main.cc tests/testing.cc)
  target_include_directories(hb_test_main PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(hb_test_main PUBLIC GTest::gtest GTest::gmock Ceres::ceres)
  target_compile_definitions(hb_test_main PRIVATE
    HB_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    HB_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  file(GLOB_RECURSE hb_test_srcs CONFIGURE_DEPENDS
       "${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cc")
  foreach(src IN LISTS hb_test_srcs)
    file(RELATIVE_PATH rel "${CMAKE_CURRENT_SOURCE_DIR}/tests" "${src}")
    if(HB_TESTS_MATCHING AND NOT rel MATCHES "${HB_TESTS_MATCHING}")
      continue()
    endif()
    get_filename_component(test_dir "${rel}" DIRECTORY)
    get_filename_component(test_name "${rel}" NAME_WE)
    if(test_dir STREQUAL "")
      set(prefix "")
      set(ctest_prefix "")
    else()
      string(REPLACE "/" "_" prefix "${test_dir}_")
      set(ctest_prefix "${test_dir}/")
    endif()
    set(exe "${prefix}${test_name}")
    # A test links the library of its folder (tests/core -> hb_core), so that
    # building one test does not build the whole tree.
    string(REGEX REPLACE "/.*" "" top_dir "${test_dir}")
    if(top_dir STREQUAL "" OR NOT TARGET hb_${top_dir})
      set(test_lib hb_experiments)
    else()
      set(test_lib hb_${top_dir})
    endif()
    add_executable(${exe} "${src}")
    target_compile_options(${exe} PRIVATE ${HB_WARNINGS})
    # Paths come from tests/testing.h (SourcePath, HandbenchExe), not from
    # definitions here, so test objects do not depend on the checkout's place.
    target_link_libraries(${exe} PRIVATE ${test_lib} hb_test_main)
    set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tests")
    gtest_discover_tests(${exe} TEST_PREFIX "${ctest_prefix}${test_name}." DISCOVERY_TIMEOUT 60
                         WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  endforeach()
endif()

# ---------------------------------------------------------------------------
# Fuzz targets (libFuzzer), one program per tests/fuzz/*_fuzz.cc, each run by
# ctest for a fixed number of inputs from its seed corpus tests/fuzz/seeds/<name>
# (docs/reliability.md says how to run them longer).
# ---------------------------------------------------------------------------
set(HB_FUZZ_RUNS 2000 CACHE STRING "Inputs each fuzz target tries when ctest runs it")
if(HB_FUZZ)
  file(GLOB hb_fuzz_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/*_fuzz.cc")
  foreach(src IN LISTS hb_fuzz_srcs)
    get_filename_component(name "${src}" NAME_WE)
    add_executable(${name} "${src}" tests/fuzz/fuzz_input.cc)
    target_compile_options(${name} PRIVATE ${HB_WARNINGS})
    target_link_libraries(${name} PRIVATE hb_experiments)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
    target_compile_definitions(${name} PRIVATE HB_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/fuzz")
    string(REGEX REPLACE "_fuzz$" "" reader "${name}")
    set(work "${CMAKE_CURRENT_BINARY_DIR}/fuzz/${reader}")
    # The first corpus folder receives what the fuzzer finds; the seeds stay untouched.
    add_test(NAME fuzz/${name}
             COMMAND $<TARGET_FILE:${name}> -runs=${HB_FUZZ_RUNS} -seed=1 -max_len=4096 -timeout=30
                     -artifact_prefix=${work}/ ${work}/corpus
                     "${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/seeds/${reader}")
    set_tests_properties(fuzz/${name} PROPERTIES LABELS fuzz)
    file(MAKE_DIRECTORY "${work}/corpus")
  endforeach()
endif()

# ---------------------------------------------------------------------------
# Benchmarks (Google Benchmark), one program per experiments/bench/*.cc.
# ---------------------------------------------------------------------------
if(HB_BUILD_BENCHMARKS)
  file(GLOB hb_bench_srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/experiments/bench/*.cc")
  foreach(src IN LISTS hb_bench_srcs)
    get_filename_component(name "${src}" NAME_WE)
    add_executable(bench_${name} "${src}")
    target_compile_options(bench_${name} PRIVATE ${HB_WARNINGS})
    target_link_libraries(bench_${name} PRIVATE hb_experiments benchmark::benchmark)
    target_compile_definitions(bench_${name} PRIVATE HB_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    set_target_properties(bench_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/bench")
  endforeach()
endif()
