# fits: Ceres fits of mu_c, phi_c and the correlations on Profiles; program fit-rheology.
add_library(rheobed_fits
  src/fit_data.cpp
  src/sqrt_j.cpp
  src/bootstrap.cpp
  src/correlation_fit.cpp
  src/diagnostics.cpp
  src/synthetic.cpp)
add_library(rheobed::fits ALIAS rheobed_fits)
target_include_directories(rheobed_fits PUBLIC include)
target_link_libraries(rheobed_fits PUBLIC rheobed::rheology PRIVATE Ceres::ceres Threads::Threads GSL::gsl)
rheobed_warnings(rheobed_fits)
