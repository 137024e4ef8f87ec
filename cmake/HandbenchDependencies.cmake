# Third-party dependencies, all from Debian 12 packages (see README and
# docs/dependencies.md). Every target name below is the one the package's
# CMake config exports, except mrcal, which ships no config.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d aruco dnn)
find_package(mujoco 2.2 REQUIRED)
find_package(HDF5 1.10 REQUIRED COMPONENTS C CXX)
find_package(yaml-cpp 0.7 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(nlohmann_json 3.11 REQUIRED)  # JSON detection files (detectors/)
find_package(simdjson 3.0 REQUIRED)  # OpenPose JSON files, parsed fast (detectors/precomputed_json.cc)
# cairo (figures as PNG and SVG from one drawing path, results/): no CMake config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
if(HB_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(HB_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# mrcal 2.2 has no CMake config: make an imported target.
find_path(MRCAL_INCLUDE_DIR mrcal/mrcal.h REQUIRED)
find_library(MRCAL_LIBRARY mrcal REQUIRED)
if(NOT TARGET mrcal::mrcal)
  add_library(mrcal::mrcal UNKNOWN IMPORTED)
  set_target_properties(mrcal::mrcal PROPERTIES
    IMPORTED_LOCATION "${MRCAL_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${MRCAL_INCLUDE_DIR}")
endif()
