function(rheobed_add_dns_test name)
  add_executable(${name} ${ARGN} mpi_main.cpp)
  target_link_libraries(${name} PRIVATE rheobed::dns GTest::gtest)
  target_compile_definitions(${name} PRIVATE RHEOBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  rheobed_warnings(${name})
  rheobed_discover(${name} unit)
endfunction()

rheobed_add_dns_test(test_dns_solver test_spectral_solver.cpp test_fluid.cpp test_ibm.cpp test_coupling.cpp test_coupled_run.cpp test_simulation.cpp test_contact.cpp test_dem.cpp test_dem_run.cpp test_model.cpp)

# MPI: one test binary under mpirun -np 2 (as root in CI: --allow-run-as-root).
add_executable(test_dns_mpi test_mpi.cpp test_dem_mpi.cpp mpi_main.cpp)
target_link_libraries(test_dns_mpi PRIVATE rheobed::dns GTest::gtest)
rheobed_warnings(test_dns_mpi)
find_program(MPIEXEC_BIN NAMES mpirun mpiexec REQUIRED)
add_test(NAME dns_mpi_one_vs_two_ranks
         COMMAND ${MPIEXEC_BIN} --allow-run-as-root --oversubscribe -np 2 $<TARGET_FILE:test_dns_mpi>)
set_tests_properties(dns_mpi_one_vs_two_ranks PROPERTIES LABELS mpi TIMEOUT 300)
# The DEM's slabs on 3 ranks: distinct lower and upper neighbours (on 2 they are the same rank); the
# channel solver with a rank that holds no x wavenumber.
add_test(NAME dns_mpi_dem_three_ranks
         COMMAND ${MPIEXEC_BIN} --allow-run-as-root --oversubscribe -np 3 $<TARGET_FILE:test_dns_mpi>
                 --gtest_filter=DemMpi.*:MpiSolver.*:CoupledMpi.*)
# Labelled oversubscribed too: 3 ranks on 2 cores under ASan took 237 s of its 300 s locally and timed out in CI
# (stop 17), so the sanitizer pass (debug preset) leaves it out; it runs in the release pass (~60 s).
set_tests_properties(dns_mpi_dem_three_ranks PROPERTIES LABELS "mpi;oversubscribed" TIMEOUT 300)

add_test(NAME run_dns_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_dns_cli_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${MPIEXEC_BIN})
set_tests_properties(run_dns_cli PROPERTIES LABELS unit TIMEOUT 600)

# Crash-safe runs: SIGKILL at 20 random moments per scene, resumed bit for bit; a full file system.
add_test(NAME run_dns_kill_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} 20)
set_tests_properties(run_dns_kill_resume PROPERTIES LABELS unit TIMEOUT 600)

# Immersed boundaries against Zick & Homsy and ten Cate (published data): minutes, so label validation.
add_test(NAME ibm_validation COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ibm_validation.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(ibm_validation PROPERTIES LABELS validation TIMEOUT 1800)

# dns/analysis (dns-profiles): kernels, lattices, balances.
add_executable(test_dns_analysis test_analysis.cpp)
target_link_libraries(test_dns_analysis PRIVATE rheobed::dns_analysis rheobed::dns GSL::gsl GTest::gtest_main)
target_compile_definitions(test_dns_analysis PRIVATE RHEOBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
rheobed_warnings(test_dns_analysis)
rheobed_discover(test_dns_analysis unit)
add_test(NAME dns_profiles_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dns_profiles_cli_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(dns_profiles_cli PROPERTIES LABELS unit TIMEOUT 600)
# The closed loop DNS -> frames -> reconstruct-images on the bundled static-base bed (issue 16; ~15 s).
add_test(NAME closed_loop COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(closed_loop PROPERTIES LABELS unit TIMEOUT 600)
# The x-balance closure and p_p on the coupled sheared bed (issue 14): minutes, so label validation.
add_test(NAME dns_profiles_validation COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dns_profiles_validation.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${MPIEXEC_BIN})
set_tests_properties(dns_profiles_validation PROPERTIES LABELS validation TIMEOUT 3600)
