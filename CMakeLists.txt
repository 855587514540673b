cmake_minimum_required(VERSION 3.25)
project(rheobed VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Rheology of mobile sediment beds: images, fits and particle-resolved DNS")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(Warnings)
include(Sanitizers)
include(GitVersion)

option(RHEOBED_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RHEOBED_BUILD_BENCH "Build the benchmarks in bench/" ON)

# Third-party libraries, all from Debian packages (scripts/install-deps.sh). Imported targets carry their
# include directories as SYSTEM, so their headers do not trip our warnings-as-errors.
find_package(PkgConfig REQUIRED)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(CLI11 REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(Threads REQUIRED)
find_package(Ceres 2.0 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)

add_subdirectory(rheology)
add_subdirectory(fits)
add_subdirectory(reconstruct)
add_subdirectory(dns)
if(RHEOBED_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(RHEOBED_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
