rheobed_add_test(test_fits
  SOURCES test_sqrt_j.cpp test_bootstrap.cpp test_correlation_fit.cpp
  LIBS rheobed::fits)
