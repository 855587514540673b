function(rheobed_add_dns_test name)
  add_executable(${name} ${ARGN} mpi_main.cpp)
  target_link_libraries(${name} PRIVATE rheobed::dns GTest::gtest)
  target_compile_definitions(${name} PRIVATE RHEOBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  rheobed_warnings(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

rheobed_add_dns_test(test_dns_solver test_spectral_solver.cpp test_fluid.cpp)
