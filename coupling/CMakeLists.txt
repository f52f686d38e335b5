add_library(basalt_coupling
  src/case.cpp
  src/case_describe.cpp
  src/output.cpp
  src/closures_report.cpp
  src/scene_mapping.cpp
  src/solve_command.cpp
  src/run_command.cpp
  src/import_fit_commands.cpp
  src/compare_command.cpp
  src/sweep_command.cpp
  src/export_deck.cpp
  src/fields_compare.cpp
  src/shallow_case.cpp
  src/shallow_command.cpp
  src/shallow_closures_command.cpp
)
target_include_directories(basalt_coupling PUBLIC include)
target_link_libraries(basalt_coupling PUBLIC basalt_continuum PRIVATE basalt_warnings
  PkgConfig::TOMLPP fmt::fmt)
target_compile_definitions(basalt_coupling PRIVATE BASALT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_include_directories(basalt_coupling PRIVATE ${CMAKE_BINARY_DIR}/generated)
add_dependencies(basalt_coupling basalt_version)
# Coarse-graining, dump readers and fits (GSL) add their sources here when present.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fields.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/fields.cmake)
endif()
target_link_libraries(basalt_coupling PUBLIC basalt_dem)

add_executable(basalt app/main.cpp)
target_link_libraries(basalt PRIVATE basalt_coupling basalt_warnings CLI11::CLI11 fmt::fmt)
set_target_properties(basalt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
