# base: the infrastructure below every module (DESIGN.md §2): HDF5 access, crash-safe writes, strict TOML
# driven by schema tables, XDMF and time-series writers, the particle-snapshot schema, provenance, input
# errors and the programs' exit codes. It depends on no other rheobed module.
# Its packages (HDF5, OpenSSL, CLI11, toml++) are found by the top-level CMakeLists.txt.
add_library(rheobed_base
  src/error.cpp
  src/format.cpp
  src/least_squares.cpp
  src/h5.cpp
  src/atomic_file.cpp
  src/paths.cpp
  src/provenance.cpp
  src/program.cpp
  src/config.cpp
  src/xdmf.cpp
  src/time_series.cpp
  src/particle_snapshot.cpp
  src/text_file.cpp)
add_library(rheobed::base ALIAS rheobed_base)
target_include_directories(rheobed_base PUBLIC include PRIVATE ${RHEOBED_VERSION_DIR})
target_include_directories(rheobed_base SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(rheobed_base
  PUBLIC ${HDF5_C_LIBRARIES} PkgConfig::TOMLPP CLI11::CLI11
  PRIVATE OpenSSL::Crypto Eigen3::Eigen)
add_dependencies(rheobed_base rheobed_git_version)
rheobed_warnings(rheobed_base)
