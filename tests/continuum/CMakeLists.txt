basalt_add_test(test_continuum
  SOURCES test_closures.cpp test_local_model.cpp test_nonlocal_model.cpp test_measured_wall.cpp
  LIBS basalt_continuum)
# The depth-averaged solver's verification (docs/shallow-numerics.md, "Verification").
basalt_add_test(test_shallow
  SOURCES test_shallow_friction.cpp test_shallow_verification.cpp test_shallow_development.cpp
  LIBS basalt_continuum)
# Closures tabulated from the nonlocal column model (docs/shallow-closures.md, "Closures from the column");
# the case-file tests read law = "table" through the coupling layer.
basalt_add_test(test_shallow_closures
  SOURCES test_shallow_closures.cpp
  LIBS basalt_coupling)
# The column BVP adds its own test executables here.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/column_tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/column_tests.cmake)
endif()
# The nonlocal model against its independent scipy implementation (bench/nonlocal_scipy.py):
# a slip base, the flat base and a no-slip base must agree to 1e-4.
execute_process(COMMAND /usr/bin/python3 -c "import scipy, numpy, tomllib"
  RESULT_VARIABLE BASALT_HAVE_SCIPY_NL OUTPUT_QUIET ERROR_QUIET)
if(BASALT_HAVE_SCIPY_NL EQUAL 0)
  foreach(ra 0 0.25 0.6)
    add_test(NAME NonlocalScipyAgreement.Ra${ra}
      COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/bench/nonlocal_scipy.py --basalt $<TARGET_FILE:basalt> --Ra ${ra})
    set_tests_properties(NonlocalScipyAgreement.Ra${ra} PROPERTIES TIMEOUT 120 LABELS verification)
  endforeach()
endif()
