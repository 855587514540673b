// GoogleTest main for the DNS suites: MPI is initialised around the tests (one rank in the unit label,
// two under mpirun in the mpi label); only rank 0 prints.
#include <gtest/gtest.h>
#include <mpi.h>

#if defined(__SANITIZE_ADDRESS__)
// OpenMPI's MPI_Init/MPI_Finalize leave allocations (in its own, partly dlopen'ed, libraries) that
// LeakSanitizer reports at exit; rheobed's own leaks are still caught by the suites that do not use MPI.
extern "C" const char* __asan_default_options() {
  return "detect_leaks=0";
}
#endif

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int result = RUN_ALL_TESTS();
  MPI_Finalize();
  return result;
}
