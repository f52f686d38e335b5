# Coarse-graining, LAMMPS/LIGGGHTS dump readers, GSL fits and the base energy balance
#. Included by coupling/CMakeLists.txt.
target_sources(basalt_coupling PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/block_average.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/coarse_grain.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/lammps_dump.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/fits.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/base_energy.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/profile_reader.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/calibrate_command.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/calibrate_column_wall.cpp
)
target_link_libraries(basalt_coupling PRIVATE GSL::gsl fmt::fmt)
