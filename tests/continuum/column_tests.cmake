# Column BVP verification tests (included by tests/continuum/CMakeLists.txt when present).
basalt_add_test(test_column
  SOURCES
    ${CMAKE_CURRENT_LIST_DIR}/column_test_model.cpp
    ${CMAKE_CURRENT_LIST_DIR}/column_test_verification.cpp
    ${CMAKE_CURRENT_LIST_DIR}/column_test_solver.cpp
  LIBS basalt_continuum)
# The tests reach the model's internal pieces (node evaluation, base state) for the MMS sources.
target_include_directories(test_column PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../../continuum/src)

# Cross-validation against the independent scipy implementation (bench/column_scipy.py), when
# Debian's /usr/bin/python3 with scipy is available: the main case must agree to 1e-4.
execute_process(COMMAND /usr/bin/python3 -c "import scipy, numpy"
  RESULT_VARIABLE BASALT_HAVE_SCIPY OUTPUT_QUIET ERROR_QUIET)
if(BASALT_HAVE_SCIPY EQUAL 0)
  add_executable(test_column_reference ${CMAKE_CURRENT_LIST_DIR}/../../bench/column_reference.cpp)
  target_link_libraries(test_column_reference PRIVATE basalt_continuum basalt_warnings)
  add_test(NAME ColumnScipyAgreement
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/../../bench/column_scipy.py
            --theta 25 --Ra 0.45 --M 22 --basalt $<TARGET_FILE:test_column_reference>)
  set_tests_properties(ColumnScipyAgreement PROPERTIES TIMEOUT 120 LABELS verification)
  # the same at the calibrated phi_c that the case files use (continuum.kinetic_phi_c)
  add_test(NAME ColumnScipyAgreement.CalibratedBulk
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/../../bench/column_scipy.py
            --theta 25 --Ra 0.45 --M 22 --phi-c 0.591649 --basalt $<TARGET_FILE:test_column_reference>)
  set_tests_properties(ColumnScipyAgreement.CalibratedBulk PROPERTIES TIMEOUT 120 LABELS verification)
  # the calibrated wall (BaseCondition::calibrated_wall) at the table's R_a = 0.45 node
  add_test(NAME ColumnScipyAgreement.CalibratedWall
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/../../bench/column_scipy.py
            --theta 25 --Ra 0.45 --M 22 --phi-c 0.591649 --wall 0.106516 0.145412
            --basalt $<TARGET_FILE:test_column_reference>)
  set_tests_properties(ColumnScipyAgreement.CalibratedWall PROPERTIES TIMEOUT 120 LABELS verification)
endif()

# Steady branches and their stability (continuum/src/column_branches.cpp).
basalt_add_test(test_column_branches
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/column_test_branches.cpp
  LIBS basalt_continuum)
target_include_directories(test_column_branches PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../../continuum/src)
