add_library(basalt_continuum
  src/closures.cpp
  src/local_model.cpp
  src/measured_wall.cpp
  src/measured_wall_cells.cpp
  src/nonlocal_model.cpp
  src/profile.cpp
  src/shallow_closure_tabulation.cpp
  src/shallow_closure_file.cpp
  src/shallow_closure_interpolant.cpp
  src/shallow_friction.cpp
  src/shallow_solver.cpp
)
target_include_directories(basalt_continuum PUBLIC include)
target_link_libraries(basalt_continuum PUBLIC basalt_geometry PRIVATE basalt_warnings)
# Column BVP sources (SUNDIALS) are listed in column.cmake when present.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/column.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/column.cmake)
endif()
