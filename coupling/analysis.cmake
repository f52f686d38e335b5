# Analysis that never touches a case: block averaging, coarse-graining, the base energy
# balance, the GSL fits, the depth-averaged fields compared. Uses neither io/ nor commands/
# (docs/contributing.md, the dependency rule). Included by coupling/CMakeLists.txt.
target_sources(basalt_coupling PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/block_average.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/coarse_grain.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/base_energy.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/least_squares.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/fits.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/analysis/fields_compare.cpp
)
target_link_libraries(basalt_coupling PRIVATE GSL::gsl fmt::fmt)
