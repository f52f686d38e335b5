# DEM whole-scene timing (plain executable; included by bench/CMakeLists.txt).
add_executable(basalt_dem_scene_bench ${CMAKE_CURRENT_LIST_DIR}/dem_scene.cpp)
target_link_libraries(basalt_dem_scene_bench PRIVATE basalt_dem basalt_warnings)
