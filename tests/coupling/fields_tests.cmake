# Tests of coarse-graining, dump reading, fits and the base energy balance.
# Included by tests/coupling/CMakeLists.txt; one gtest executable, one ctest entry per test.
basalt_add_test(test_fields
  SOURCES
    ${CMAKE_CURRENT_LIST_DIR}/test_fields_block.cpp
    ${CMAKE_CURRENT_LIST_DIR}/test_fields_cg.cpp
    ${CMAKE_CURRENT_LIST_DIR}/test_fields_stress.cpp
    ${CMAKE_CURRENT_LIST_DIR}/test_fields_dump.cpp
    ${CMAKE_CURRENT_LIST_DIR}/test_fields_fits.cpp
    ${CMAKE_CURRENT_LIST_DIR}/test_fields_laws.cpp
  LIBS basalt_coupling)
