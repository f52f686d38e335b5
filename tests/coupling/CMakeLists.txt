basalt_add_test(test_coupling
  SOURCES test_case.cpp test_output.cpp test_export.cpp test_fields_compare.cpp
          test_effective_roughness.cpp test_calibrate_pouliquen.cpp test_calibrate_development.cpp
          test_wall_shear_profiles.cpp
  LIBS basalt_coupling)
# Sweep files read through toml_section.hpp: the shipped sweeps' specs, the refusals' messages.
basalt_add_test(test_sweep_input
  SOURCES test_sweep_input.cpp
  LIBS basalt_coupling)
# DEM -> coarse-graining chain against the momentum balance of a steady chute.
basalt_add_test(test_chute_momentum
  SOURCES test_chute_momentum.cpp
  LIBS basalt_coupling basalt_dem LABEL slow)
# The base's traction against the weight and the down-slope drive (the unsteady momentum
# balance where the flow is not steady), on every base kind.
basalt_add_test(test_base_balances
  SOURCES test_base_balances.cpp
  LIBS basalt_coupling basalt_dem LABEL slow)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fields_tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/fields_tests.cmake)
endif()
# basalt's DEM against a stored LIGGGHTS fixture of the same scene and state.
basalt_add_test(test_crossval_liggghts
  SOURCES test_crossval_liggghts.cpp
  LIBS basalt_coupling basalt_dem LABEL slow)
# Hostile case files and what runs on the accepted ones; time-boxed for CI,
# BASALT_FUZZ_SCALE=N for more.
basalt_add_test(test_case_fuzz
  SOURCES test_case_fuzz.cpp
  LIBS basalt_coupling basalt_dem LABEL slow)
# Corrupted dumps (basalt import) and sweep files (basalt sweep): refused naming the file, or
# run without NaN; time-boxed for CI, BASALT_FUZZ_SCALE=N for more.
basalt_add_test(test_input_fuzz
  SOURCES test_input_fuzz.cpp
  LIBS basalt_coupling LABEL slow)
target_compile_definitions(test_input_fuzz PRIVATE BASALT_EXE="$<TARGET_FILE:basalt>")
add_dependencies(test_input_fuzz basalt)
