# Tests of the Python report and plot scripts (scripts/, coupling/scripts/), run with the system
# Python that setup.sh provides numpy and matplotlib for.
add_test(NAME scripts.validation_report
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_validation_report.py ${CMAKE_SOURCE_DIR})
add_test(NAME scripts.basal_order
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_basal_order.py ${CMAKE_SOURCE_DIR})
add_test(NAME scripts.plot_sweep
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_sweep.py ${CMAKE_SOURCE_DIR})
add_test(NAME scripts.flow_rule_report
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_flow_rule_report.py ${CMAKE_SOURCE_DIR})
set_tests_properties(scripts.validation_report scripts.basal_order scripts.plot_sweep scripts.flow_rule_report
                     PROPERTIES LABELS scripts)
# its stored-run tests need the compiled module (skipped without it)
set_tests_properties(scripts.flow_rule_report PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
