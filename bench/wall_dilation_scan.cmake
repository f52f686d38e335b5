# The calibrated wall's dilation each stored DEM run asks for, with the flow-base contact number
# at that wall (bench/wall_contact_time.py).
add_executable(basalt_wall_dilation_scan ${CMAKE_CURRENT_LIST_DIR}/wall_dilation_scan.cpp)
target_link_libraries(basalt_wall_dilation_scan PRIVATE basalt_coupling basalt_warnings)
