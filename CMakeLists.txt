# One build for the C++ core (kin_core), its tests and its Python module.
cmake_minimum_required(VERSION 3.18)
project(oos LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

if(DEFINED SKBUILD)
  set(_oos_python_default ON)
else()
  set(_oos_python_default OFF)
endif()
option(OOS_BUILD_PYTHON "Build the kin_core Python module" ${_oos_python_default})
option(OOS_BUILD_TESTS "Build the C++ tests (ctest)" OFF)

if(OOS_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(cpp/kin_core)
