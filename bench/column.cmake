# Column BVP benchmarks: Google Benchmark kernels and the reference printer used by the scripts
# bench/column_scipy.py (independent scipy implementation) and bench/column_work_precision.py.
add_executable(column_reference ${CMAKE_CURRENT_LIST_DIR}/column_reference.cpp)
target_link_libraries(column_reference PRIVATE basalt_continuum basalt_warnings)
add_executable(bench_column ${CMAKE_CURRENT_LIST_DIR}/column_bench.cpp)
target_link_libraries(bench_column PRIVATE basalt_continuum basalt_warnings benchmark::benchmark)
add_executable(column_stress ${CMAKE_CURRENT_LIST_DIR}/column_stress.cpp)
target_link_libraries(column_stress PRIVATE basalt_continuum basalt_warnings)
