rheobed_add_test(test_reconstruct
  SOURCES test_experiment.cpp
  LIBS rheobed::reconstruct)
