# Column BVP of extended kinetic theory (SUNDIALS KINSOL + band linear solver).
target_sources(basalt_continuum PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/src/column_model.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_domain.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_kinsol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_newton.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_problem.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_strategies.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_refine.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_result.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_solver.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_sweep.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_branches.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_branch_parameter.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_arclength.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_branch_trace.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_stability.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_branch_report.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/column_band_jacobian.cpp)
target_link_libraries(basalt_continuum PRIVATE
  SUNDIALS::kinsol_shared SUNDIALS::nvecserial_shared SUNDIALS::sunlinsolband_shared
  SUNDIALS::sunmatrixband_shared)
# Branches: the bordered continuation and the stability eigenproblem (column_arclength.cpp,
# column_stability.cpp, column_band_jacobian.cpp and the units beside them).
target_link_libraries(basalt_continuum PRIVATE Eigen3::Eigen)
find_package(Threads REQUIRED)
target_link_libraries(basalt_continuum PRIVATE Threads::Threads)
