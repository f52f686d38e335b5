include(GoogleTest)

# One gtest executable per module; each test case becomes one ctest entry.
# Labels (`ctest -L NAME`): unit (GoogleTest executables that run in seconds), slow (those with a
# DEM run or a fuzz campaign in them), verification (independent implementations: scipy), cli,
# python, scripts, peers (needs LIGGGHTS or LAMMPS). `ctest -L unit` is the quick check.
function(basalt_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main basalt_warnings)
  target_compile_definitions(${name} PRIVATE
    BASALT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BASALT_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${T_LABEL})
endfunction()

foreach(sub continuum coupling dem cli scripts)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# The Python module's pytest suite (tests/python), against the CLI built beside it.
if(BASALT_BUILD_PYTHON)
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 900 LABELS python
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;BASALT_EXE=$<TARGET_FILE:basalt>;PYTHONDONTWRITEBYTECODE=1")
endif()
