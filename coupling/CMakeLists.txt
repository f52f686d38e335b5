# One library in three roles (docs/contributing.md, "Layout and the dependency rule"): the input
# and file formats (src/io/), the analysis of profiles and fields (src/analysis/) and the
# commands (src/commands/), each listing its sources in its own .cmake.
add_library(basalt_coupling)
include(${CMAKE_CURRENT_SOURCE_DIR}/io.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/analysis.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/commands.cmake)
target_include_directories(basalt_coupling PUBLIC include PRIVATE src)
target_link_libraries(basalt_coupling PUBLIC basalt_continuum PRIVATE basalt_warnings
  PkgConfig::TOMLPP fmt::fmt)
# The plotting scripts travel with the binary that runs them: copied next to the executable
# (build/scripts), into the Python package (python/basalt/scripts), and installed under
# share/basalt/scripts; the code finds them relative to the file it was loaded from. Their
# interpreter is the Python found at configure time (Debian's, whose matplotlib they use),
# BASALT_PYTHON at run time overrides it.
if(NOT BASALT_PLOT_PYTHON)
  if(Python_EXECUTABLE)
    set(_plot_python ${Python_EXECUTABLE})
  elseif(EXISTS /usr/bin/python3)
    set(_plot_python /usr/bin/python3)
  else()
    set(_plot_python python3)
  endif()
  set(BASALT_PLOT_PYTHON ${_plot_python} CACHE STRING "the Python that runs the plotting scripts")
endif()
target_compile_definitions(basalt_coupling PRIVATE BASALT_PLOT_PYTHON="${BASALT_PLOT_PYTHON}")
target_link_libraries(basalt_coupling PRIVATE ${CMAKE_DL_LIBS})
add_custom_target(basalt_scripts ALL
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/scripts ${CMAKE_BINARY_DIR}/scripts
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/scripts
          ${CMAKE_BINARY_DIR}/python/basalt/scripts
  COMMENT "plotting scripts beside the executable and in the Python package")
add_dependencies(basalt_coupling basalt_scripts)
install(DIRECTORY scripts/ DESTINATION share/basalt/scripts)
target_include_directories(basalt_coupling PRIVATE ${CMAKE_BINARY_DIR}/generated)
add_dependencies(basalt_coupling basalt_version)
target_link_libraries(basalt_coupling PUBLIC basalt_dem)

add_executable(basalt app/main.cpp)
target_link_libraries(basalt PRIVATE basalt_coupling basalt_warnings CLI11::CLI11 fmt::fmt)
set_target_properties(basalt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS basalt RUNTIME DESTINATION bin)
