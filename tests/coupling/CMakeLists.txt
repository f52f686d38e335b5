basalt_add_test(test_coupling
  SOURCES test_case.cpp test_output.cpp
  LIBS basalt_coupling)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fields_tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/fields_tests.cmake)
endif()
