rheobed_add_test(test_reconstruct
  SOURCES test_experiment.cpp test_piv.cpp test_image_method.cpp
  LIBS rheobed::reconstruct)
rheobed_add_test(test_render
  SOURCES test_render.cpp
  LIBS rheobed::reconstruct)
target_include_directories(test_render SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_render PRIVATE ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)

add_test(NAME reconstruct_images_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(reconstruct_images_cli PROPERTIES LABELS unit TIMEOUT 300)
