basalt_add_test(test_continuum
  SOURCES test_closures.cpp test_local_model.cpp test_nonlocal_model.cpp
  LIBS basalt_continuum)
# The column BVP adds its own test executables here.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/column_tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/column_tests.cmake)
endif()
