# dns: the particle-resolved reference engine. Depends on base alone (DESIGN.md §2).
find_package(MPI REQUIRED COMPONENTS C GLOBAL)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET GLOBAL fftw3)
find_library(FFTW3_MPI_LIBRARY NAMES fftw3_mpi REQUIRED)

add_library(rheobed_dns
  src/domain.cpp
  src/spectral_solver.cpp
  src/halo.cpp
  src/fluid.cpp
  src/ibm.cpp
  src/array_drag.cpp
  src/inner_fluid.cpp
  src/free_bodies.cpp
  src/coupling.cpp
  src/tracks.cpp
  src/scene.cpp
  src/simulation.cpp
  src/contact.cpp
  src/particle_set.cpp
  src/particle_slabs.cpp
  src/interactions.cpp
  src/dem.cpp
  src/integrator.cpp
  src/bed.cpp
  src/particle_io.cpp
  src/model.cpp)
add_library(rheobed::dns ALIAS rheobed_dns)
# The inner-fluid integrals' corner lattice and the markers' delta weights take square roots of
# non-negative numbers: without errno they are one instruction each and the lattice's loop vectorises
# (inner_fluid.cpp, ibm.cpp; bit for bit the same values, the square root being exact either way).
set_source_files_properties(src/inner_fluid.cpp src/ibm.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
target_include_directories(rheobed_dns PUBLIC include PRIVATE src ${RHEOBED_VERSION_DIR})
target_link_libraries(rheobed_dns PUBLIC rheobed::base MPI::MPI_C ${FFTW3_MPI_LIBRARY} PkgConfig::FFTW3)
# The C API only: keep OpenMPI's deprecated C++ bindings out of every translation unit.
target_compile_definitions(rheobed_dns PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
add_dependencies(rheobed_dns rheobed_git_version)
rheobed_warnings(rheobed_dns)

add_executable(run-dns app/run_dns.cpp)
target_link_libraries(run-dns PRIVATE rheobed::dns CLI11::CLI11)
rheobed_warnings(run-dns)

# Validation program of the immersed boundaries (issue 13 §5): Zick & Homsy's simple cubic array.
add_executable(ibm-array-drag app/ibm_array_drag.cpp)
target_link_libraries(ibm-array-drag PRIVATE rheobed::dns CLI11::CLI11)
rheobed_warnings(ibm-array-drag)
# ten Cate's settling sphere (issue 13 §5), free sphere without the DEM.
add_executable(ibm-settling-sphere app/ibm_settling_sphere.cpp)
target_link_libraries(ibm-settling-sphere PRIVATE rheobed::dns CLI11::CLI11)
rheobed_warnings(ibm-settling-sphere)
# Gondret's sphere-wall rebound (issue 13 §5), the coupled IBM-DEM engine.
add_executable(ibm-sphere-wall app/ibm_sphere_wall.cpp)
target_link_libraries(ibm-sphere-wall PRIVATE rheobed::dns CLI11::CLI11)
rheobed_warnings(ibm-sphere-wall)
add_subdirectory(analysis)
