cmake_minimum_required(VERSION 3.25)
project(basalt VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BASALT_BUILD_TESTS "Build the test suite" ON)
option(BASALT_BUILD_BENCH "Build the Google Benchmark kernels" ON)
option(BASALT_NATIVE "Tune for the build machine (-march=native)" OFF)

# Warnings for every target of the project, not for third-party headers.
add_library(basalt_warnings INTERFACE)
target_compile_options(basalt_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
if(BASALT_NATIVE)
  target_compile_options(basalt_warnings INTERFACE -march=native)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GSL 2.7 REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# The code version, written into every output header. It is taken at build time, not at
# configure time: a build directory configured once and rebuilt many times must not stamp its
# outputs with the commit it was configured at.
set(BASALT_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/basalt_version.hpp)
add_custom_target(basalt_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${BASALT_VERSION_HEADER}
          -DPROJECT_VERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake
  BYPRODUCTS ${BASALT_VERSION_HEADER}
  COMMENT "basalt version from git describe")

# The Python module (python/, docs/python.md) is built when pybind11 and Python's headers are
# present (Debian: pybind11-dev, python3-dev; scripts/setup.sh installs them). It links the
# static libraries into a shared object, so they are compiled position-independent (Debian's
# compiler makes position-independent executables anyway).
option(BASALT_BUILD_PYTHON "Build the Python module (needs pybind11)" ON)
if(BASALT_BUILD_PYTHON)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)  # Debian's, whose numpy the module uses
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    set(BASALT_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING "where `make install` puts the module")
  else()
    message(WARNING "basalt: pybind11 or Python headers not found; the Python module is not built")
    set(BASALT_BUILD_PYTHON OFF)
  endif()
endif()

add_subdirectory(geometry)
add_subdirectory(dem)
add_subdirectory(continuum)
add_subdirectory(coupling)
if(BASALT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(BASALT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(BASALT_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
