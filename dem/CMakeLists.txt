# basalt_dem: the particle engine (docs/dem.md).
find_package(CGAL REQUIRED)

add_library(basalt_dem STATIC
  src/contact_law.cpp
  src/base.cpp
  src/engine.cpp
  src/neighbour_list.cpp
  src/force_loop.cpp
  src/contact_law_pass.cpp
  src/integration.cpp
  src/checkpoint.cpp
  src/output.cpp
  src/simulation.cpp
)
target_include_directories(basalt_dem PUBLIC include)
target_link_libraries(basalt_dem PUBLIC OpenMP::OpenMP_CXX basalt_geometry PRIVATE basalt_warnings)
target_compile_features(basalt_dem PUBLIC cxx_std_20)

# CGAL is header-heavy and slow to compile: it is confined to this one object library.
add_library(basalt_dem_cgal OBJECT src/roughness_cgal.cpp)
target_include_directories(basalt_dem_cgal PRIVATE include)
target_link_libraries(basalt_dem_cgal PRIVATE CGAL::CGAL basalt_geometry)
target_sources(basalt_dem PRIVATE $<TARGET_OBJECTS:basalt_dem_cgal>)
# Link-only: CGAL's usage requirements (e.g. -frounding-math) must not reach the engine sources.
target_link_libraries(basalt_dem PRIVATE $<LINK_ONLY:CGAL::CGAL>)
