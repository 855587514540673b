rheobed_add_test(test_rheology
  SOURCES test_correlations.cpp test_quantities.cpp test_two_phase.cpp test_drag_coupled.cpp test_profile_io.cpp test_bed_flow.cpp
  LIBS rheobed::rheology)
target_include_directories(test_rheology SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_rheology PRIVATE ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)
