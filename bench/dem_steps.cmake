# Timing driver for the peer comparison (bench/peer_compare.py).
add_executable(basalt_dem_steps ${CMAKE_CURRENT_LIST_DIR}/dem_steps.cpp)
target_link_libraries(basalt_dem_steps PRIVATE basalt_coupling basalt_warnings)

# Slope-drop driver for the h_stop cross-check against LIGGGHTS (bench/slope_hold_liggghts.sh).
add_executable(basalt_slope_hold ${CMAKE_CURRENT_LIST_DIR}/slope_hold.cpp)
target_link_libraries(basalt_slope_hold PRIVATE basalt_coupling basalt_warnings)
