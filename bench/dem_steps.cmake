# Timing driver for the peer comparison (bench/peer_compare.py).
add_executable(basalt_dem_steps ${CMAKE_CURRENT_LIST_DIR}/dem_steps.cpp)
target_link_libraries(basalt_dem_steps PRIVATE basalt_coupling basalt_warnings)
