# GoogleTest suites mirroring the modules. Labels: unit (fast, default), mpi (mpiexec -n 2),
# validation (slow physics studies: ctest -L validation).
function(rheobed_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE RHEOBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  rheobed_warnings(${name})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(rheology)
add_subdirectory(fits)
add_subdirectory(reconstruct)
add_subdirectory(dns)
