rheobed_add_test(test_fits
  SOURCES test_sqrt_j.cpp test_bootstrap.cpp test_correlation_fit.cpp
  LIBS rheobed::fits GSL::gsl)

add_test(NAME fit_rheology_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(fit_rheology_cli PROPERTIES LABELS unit TIMEOUT 300)
