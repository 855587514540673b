# rheology: constitutive laws, rheological quantities, the two-phase model, the Profile type and its I/O.
add_library(rheobed_rheology
  src/correlations.cpp
  src/quantities.cpp
  src/interpolation.cpp
  src/two_phase.cpp
  src/profile.cpp
  src/profile_io.cpp
  src/hdf5_file.cpp
  src/atomic_file.cpp
  src/provenance.cpp)
add_library(rheobed::rheology ALIAS rheobed_rheology)
target_include_directories(rheobed_rheology
  PUBLIC include
  PRIVATE src ${RHEOBED_VERSION_DIR})
target_include_directories(rheobed_rheology SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(rheobed_rheology
  PRIVATE GSL::gsl ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json OpenSSL::Crypto)
add_dependencies(rheobed_rheology rheobed_git_version)
rheobed_warnings(rheobed_rheology)

add_executable(rheology-correlations app/rheology_correlations.cpp)
target_link_libraries(rheology-correlations PRIVATE rheobed::rheology CLI11::CLI11)
rheobed_warnings(rheology-correlations)
