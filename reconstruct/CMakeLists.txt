# reconstruct: experiment frames -> Profile (frame I/O, grey-level profile, interface, laser fit, phi, PIV,
# Couette-Poiseuille reconstruction), the synthetic laser-sheet renderer; programs reconstruct-images and
# render-frames.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(rheobed_reconstruct
  src/experiment.cpp
  src/frames.cpp
  src/grey_level.cpp
  src/piv.cpp
  # renderer sources (render.cpp, packing.cpp) are added below this line
  )
add_library(rheobed::reconstruct ALIAS rheobed_reconstruct)
target_include_directories(rheobed_reconstruct PUBLIC include PRIVATE src)
target_include_directories(rheobed_reconstruct SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rheobed_reconstruct
  PUBLIC rheobed::rheology ${OpenCV_LIBS}
  PRIVATE PkgConfig::TOMLPP PkgConfig::FFTW3F OpenMP::OpenMP_CXX ${HDF5_C_LIBRARIES})
target_include_directories(rheobed_reconstruct SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
rheobed_warnings(rheobed_reconstruct)
