# rheology: constitutive laws, rheological quantities, the two-phase model, the Profile type and its I/O.
add_library(rheobed_rheology
  src/correlations.cpp
  src/quantities.cpp
  src/interpolation.cpp
  src/two_phase.cpp
  src/drag_coupled.cpp
  src/bed_flow.cpp
  src/profile.cpp
  src/profile_io.cpp)
add_library(rheobed::rheology ALIAS rheobed_rheology)
target_include_directories(rheobed_rheology PUBLIC include PRIVATE src)
target_link_libraries(rheobed_rheology PUBLIC rheobed::base PRIVATE GSL::gsl nlohmann_json::nlohmann_json)
rheobed_warnings(rheobed_rheology)

add_executable(rheology-correlations app/rheology_correlations.cpp)
target_link_libraries(rheology-correlations PRIVATE rheobed::rheology CLI11::CLI11)
rheobed_warnings(rheology-correlations)
