# Two threads over the memory-bound part of a step: shared arrays against each thread's own
# (bench/thread_stream.cpp; docs/performance.md, "Against the targets").
find_package(OpenMP REQUIRED)
add_executable(basalt_thread_stream ${CMAKE_CURRENT_LIST_DIR}/thread_stream.cpp)
target_link_libraries(basalt_thread_stream PRIVATE OpenMP::OpenMP_CXX basalt_warnings)
