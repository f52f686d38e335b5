# The commands behind coupling/app/main.cpp: one *_command.cpp per command, the calibrations and
# the closures report. May use io/ and analysis/ (docs/contributing.md, the dependency rule).
# Included by coupling/CMakeLists.txt.
target_sources(basalt_coupling PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/closures_report.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/solve_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/run_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/flow_start.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/import_fit_commands.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/compare_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/compare_fields_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/sweep_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/shallow_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/shear_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/wall_shear_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/shallow_closures_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/calibrate_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/calibrate_column_wall.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/calibrate_pouliquen.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/calibrate_development.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/commands/branches_command.cpp
)
