# reconstruct: experiment frames -> Profile (frame I/O, grey-level profile, interface, laser fit, phi, PIV,
# Couette-Poiseuille reconstruction), the synthetic laser-sheet renderer; programs reconstruct-images and
# render-frames.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs GLOBAL)
find_package(OpenMP REQUIRED COMPONENTS CXX GLOBAL)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET GLOBAL fftw3f)

add_library(rheobed_reconstruct
  src/experiment.cpp
  src/frames.cpp
  src/grey_level.cpp
  src/piv.cpp
  src/bspline.cpp
  src/analysis.cpp
  src/truth.cpp
  src/manifest.cpp
  src/tilt.cpp
  # renderer sources (render.cpp, packing.cpp) are added below this line
  src/packing.cpp
  src/render.cpp
  )
add_library(rheobed::reconstruct ALIAS rheobed_reconstruct)
target_include_directories(rheobed_reconstruct PUBLIC include PRIVATE src)
target_include_directories(rheobed_reconstruct SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rheobed_reconstruct
  PUBLIC rheobed::rheology ${OpenCV_LIBS}
  PRIVATE PkgConfig::FFTW3F OpenMP::OpenMP_CXX)
rheobed_warnings(rheobed_reconstruct)

# The renderer writes truth.json.
target_link_libraries(rheobed_reconstruct PRIVATE nlohmann_json::nlohmann_json)
add_executable(render-frames app/render_frames.cpp)
target_link_libraries(render-frames PRIVATE rheobed::reconstruct CLI11::CLI11)
rheobed_warnings(render-frames)

add_executable(reconstruct-images app/reconstruct_images.cpp)
target_link_libraries(reconstruct-images PRIVATE rheobed::reconstruct CLI11::CLI11)
target_compile_definitions(reconstruct-images PRIVATE RHEOBED_SCRIPT_DIR="${CMAKE_SOURCE_DIR}/scripts")
rheobed_warnings(reconstruct-images)
