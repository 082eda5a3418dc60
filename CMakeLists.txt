cmake_minimum_required(VERSION 3.25)
project(edgecarve VERSION 0.1.0 DESCRIPTION "Incremental edge-point manifold mapping daemon" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EDGECARVE_TESTS_ENABLED "Build the GoogleTest suite" ON)
option(EDGECARVE_BENCHMARKS_ENABLED "Build the Google Benchmark programs" ON)
option(EDGECARVE_WERROR_ENABLED "Treat warnings in project code as errors" ON)
option(EDGECARVE_ASAN_ENABLED "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EDGECARVE_TSAN_ENABLED "Build with ThreadSanitizer" OFF)
option(EDGECARVE_FUZZ_ENABLED "Build libFuzzer targets (needs clang)" OFF)
option(EDGECARVE_MAN_ENABLED "Render and install the manual pages (needs scdoc)" ON)
option(EDGECARVE_CLANG_TIDY_ENABLED "Run clang-tidy on every project target" OFF)
option(EDGECARVE_ODR_CHECK "Link with LTO so that GCC reports one-definition-rule violations (-Werror=odr)" OFF)

if(EDGECARVE_ASAN_ENABLED AND EDGECARVE_TSAN_ENABLED)
  message(FATAL_ERROR "ASan and TSan cannot be combined; configure two build trees")
endif()

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake" /usr/share/cmake/geographiclib)
include(EdgecarveTargets)
include(EdgecarveBackends)
include(GNUInstallDirs)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video features2d calib3d)
find_package(CGAL 5 REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# Everything the data-driven tests and benchmarks read lives outside the
# repository; this is only the default, overridable by EDGECARVE_DATA_DIR.
set(EDGECARVE_DEFAULT_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data"
    CACHE PATH "Default location of the shared KITTI sample")

if(EDGECARVE_TESTS_ENABLED)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(EDGECARVE_BENCHMARKS_ENABLED)
  find_package(benchmark REQUIRED)
endif()

# Layer order (enforced by the links below): core <- drivers <- daemon; tools use any.
add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(daemon)
add_subdirectory(tools)
if(EDGECARVE_MAN_ENABLED)
  add_subdirectory(docs/man)
endif()
if(EDGECARVE_TESTS_ENABLED)
  add_subdirectory(tests)
endif()
# Fuzz targets also build without the test suite (tests/CMakeLists.txt adds
# them when it is enabled).
if(EDGECARVE_FUZZ_ENABLED AND NOT EDGECARVE_TESTS_ENABLED)
  add_subdirectory(tests/fuzz)
endif()
