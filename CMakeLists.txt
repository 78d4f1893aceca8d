cmake_minimum_required(VERSION 3.25)
project(propdune VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Proppant dune placement in slickwater fractures: ROM calculator and coarse CFD-DEM")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

option(PROPDUNE_BUILD_TESTS "Build the Catch2 tests" ON)
option(PROPDUNE_BUILD_BENCH "Build the Google Benchmark benchmarks" ON)
option(PROPDUNE_FUZZ "Build the libFuzzer targets (needs clang: -DCMAKE_CXX_COMPILER=clang++)" OFF)

include(cmake/Warnings.cmake)
include(cmake/Sanitizers.cmake)
include(cmake/Dependencies.cmake)

add_subdirectory(src)
if(PROPDUNE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PROPDUNE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PROPDUNE_FUZZ)
  add_subdirectory(fuzz)
endif()
