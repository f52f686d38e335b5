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
  # and with the calibrated wall layer (W3) of the shipped table on the R_a = 0.25 node, H = 20 d,
  # with the correlation length floored at d as the case files' column has it (L < d over the top
  # and above 1.7 d here: without the floor Q_base is 1.064 instead of 0.694).
  # The layer's own shear work feeds the interior, so Q_base (about 0.7, against 25 without the
  # layer) is a difference of large terms: at basalt's default mesh it carries a discretisation
  # error of 3.5e-4 (0.693813; with refine tolerance 2e-8 0.693575, 0.693576, 0.693578 at mesh
  # density 1, 2, 4; scipy 0.693566), so the comparison runs on the refined mesh (scipy at
  # tol 1e-7: at 1e-8 solve_bvp runs out of nodes at the layer's edge).
  add_test(NAME ColumnScipyAgreement.CalibratedWallLayer
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/../../bench/column_scipy.py
            --theta 25 --Ra 0.25 --M 12 --phi-c 0.591649 --wall 0.118645 0.445074 --wall-layer 0.622575 0.774726 --length-floor
            --basalt-mesh 4 2e-8 10 --tol 1e-7 --basalt $<TARGET_FILE:test_column_reference>)
  set_tests_properties(ColumnScipyAgreement.CalibratedWallLayer PROPERTIES TIMEOUT 120 LABELS verification)
  # and on the no-slip R_a = 0.55 node, whose layer dissipates its extra shear work in place (W4):
  # the source of the fluctuation energy there is the shear work less (1 - omega) S gammadot
  add_test(NAME ColumnScipyAgreement.CalibratedWallLayerDissipatingInPlace
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/../../bench/column_scipy.py
            --theta 25 --Ra 0.55 --M 12 --phi-c 0.591649 --wall 0.0854821 0.010977 --wall-layer 0.622575 0.774726
            --layer-dissipated 1 --length-floor
            --basalt-mesh 4 2e-8 10 --tol 1e-7 --basalt $<TARGET_FILE:test_column_reference>)
  set_tests_properties(ColumnScipyAgreement.CalibratedWallLayerDissipatingInPlace PROPERTIES TIMEOUT 120
                       LABELS verification)
endif()

# Steady branches and their stability (continuum/src/column_branches.cpp).
basalt_add_test(test_column_branches
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/column_test_branches.cpp
  LIBS basalt_continuum)
target_include_directories(test_column_branches PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../../continuum/src)
