# basalt_dem: the particle engine (docs/dem.md).
find_package(CGAL REQUIRED)

add_library(basalt_dem STATIC
  src/contact_law.cpp
  src/base.cpp
  src/engine.cpp
  src/neighbour_list.cpp
  src/force_loop.cpp
  src/contact_law_pass.cpp
  src/contact_select.cpp
  src/kick_drift.cpp
  src/simd/dispatch.cpp
  src/integration.cpp
  src/checkpoint.cpp
  src/output.cpp
  src/simulation.cpp
  src/protocol_state.cpp
  src/steady_state.cpp
  src/hstop.cpp
  src/simple_shear.cpp
  src/wall_shear.cpp
)
target_include_directories(basalt_dem PUBLIC include)
target_link_libraries(basalt_dem PUBLIC OpenMP::OpenMP_CXX basalt_geometry PRIVATE basalt_warnings
  basalt_xsimd)
target_compile_features(basalt_dem PUBLIC cxx_std_20)

# The vector kernels of the contact laws and the distance test (docs/dem-force-loop.md, "Vector contact
# laws"): their sources compiled once per instruction set with that set's flags, whatever BASALT_NATIVE says; the engine picks
# one at run time (src/simd/dispatch.cpp). xsimd is header only (Debian: libxsimd-dev); its
# headers are taken from its CMake config, not its target, whose link interface names the
# optional xtl library (Debian's 8.1 config), which basalt does not use.
find_package(xsimd 8 REQUIRED CONFIG)
add_library(basalt_xsimd INTERFACE)
target_include_directories(basalt_xsimd SYSTEM INTERFACE ${xsimd_INCLUDE_DIRS})
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(BASALT_SIMD_LEVELS SSE2 AVX2 AVX512)
  set(BASALT_SIMD_FLAGS_SSE2 -msse2)
  set(BASALT_SIMD_FLAGS_AVX2 -mavx2 -mfma)
  # (GCC 12 warns of the deliberately undefined register of _mm512_undefined_pd in its own
  # avx512fintrin.h, through xsimd's inlined calls.)
  set(BASALT_SIMD_FLAGS_AVX512 -mavx512f -mavx2 -mfma -Wno-uninitialized -Wno-maybe-uninitialized)
endif()
# The distance test and the flow-flow gather (passes 1 and 2 of the force loop,
# src/contact_select.hpp, src/contact_gather.hpp) and the first half of a step (src/kick_drift.hpp)
# are compiled the same way for SSE2 and AVX2 (AVX-512 runs AVX2's: src/simd/select_kernels.cpp
# says why), and at every level, scalar included, without contraction of a * b + c into an FMA,
# so that each level rounds as the scalar code does: the same contacts, the same geometry, the
# same positions (the laws keep the contraction).
set(BASALT_SELECT_LEVELS SSE2 AVX2)
set(BASALT_NO_CONTRACTION $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
set_source_files_properties(src/contact_select.cpp src/simd/select_kernels.cpp src/kick_drift.cpp
  src/simd/drift_kernels.cpp PROPERTIES COMPILE_OPTIONS "${BASALT_NO_CONTRACTION}")
foreach(level IN LISTS BASALT_SIMD_LEVELS)
  string(TOLOWER ${level} lower)
  add_library(basalt_dem_simd_${lower} OBJECT src/simd/law_kernels.cpp)
  if(level IN_LIST BASALT_SELECT_LEVELS)
    target_sources(basalt_dem_simd_${lower} PRIVATE src/simd/select_kernels.cpp src/simd/drift_kernels.cpp)
  endif()
  target_include_directories(basalt_dem_simd_${lower} PRIVATE include)
  target_compile_definitions(basalt_dem_simd_${lower} PRIVATE BASALT_SIMD_${level})
  target_compile_options(basalt_dem_simd_${lower} PRIVATE ${BASALT_SIMD_FLAGS_${level}})
  target_link_libraries(basalt_dem_simd_${lower} PRIVATE basalt_xsimd basalt_geometry basalt_warnings)
  target_sources(basalt_dem PRIVATE $<TARGET_OBJECTS:basalt_dem_simd_${lower}>)
  target_compile_definitions(basalt_dem PRIVATE BASALT_HAVE_SIMD_${level})
endforeach()

# CGAL is header-heavy and slow to compile: it is confined to this one object library.
add_library(basalt_dem_cgal OBJECT src/roughness_cgal.cpp)
target_include_directories(basalt_dem_cgal PRIVATE include)
target_link_libraries(basalt_dem_cgal PRIVATE CGAL::CGAL basalt_geometry)
target_sources(basalt_dem PRIVATE $<TARGET_OBJECTS:basalt_dem_cgal>)
# Link-only: CGAL's usage requirements (e.g. -frounding-math) must not reach the engine sources.
target_link_libraries(basalt_dem PRIVATE $<LINK_ONLY:CGAL::CGAL>)
