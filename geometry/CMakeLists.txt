# basalt_geometry: the formulas of the base and grain geometry that the DEM, the continuum
# models and the case check share (header only, the standard library alone).
add_library(basalt_geometry INTERFACE)
target_include_directories(basalt_geometry INTERFACE include)
target_compile_features(basalt_geometry INTERFACE cxx_std_20)
