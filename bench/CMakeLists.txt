# Google Benchmark kernels; whole-scene comparisons are scripts in this folder.
file(GLOB BENCH_CMAKE ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${BENCH_CMAKE})
  include(${f})
endforeach()
