cmake_minimum_required(VERSION 3.20)
project(tracksettle VERSION 0.1.0 LANGUAGES CXX)

# Release unless the caller says otherwise: the physics runs are long and the benchmarks
# compare against an optimised LAMMPS.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Code version recorded with every calibration: project version plus the git commit at configure
# time (re-run cmake after committing to refresh it).
set(TRACKSETTLE_VERSION "${PROJECT_VERSION}")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE _ts_git OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _ts_git_rc)
  if(_ts_git_rc EQUAL 0 AND _ts_git)
    set(TRACKSETTLE_VERSION "${PROJECT_VERSION}+g${_ts_git}")
  endif()
endif()

option(TRACKSETTLE_RUNTIME_ONLY "Build only msgs/ and runtime/ (embedded daemon)" OFF)
option(TRACKSETTLE_NATIVE "Tune the offline code for this CPU (-march=native)" ON)
option(TRACKSETTLE_MPI "Build campaigns with MPI when libopenmpi-dev is installed (optional)" ON)
option(TRACKSETTLE_WERROR "Treat warnings in project code as errors" ON)

# Warnings for project code only (generated LCM headers and third-party headers are excluded
# by being SYSTEM includes).
add_library(ts_warnings INTERFACE)
target_compile_options(ts_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion $<$<BOOL:${TRACKSETTLE_WERROR}>:-Werror>
  # GCC 12 reports false -Wrestrict positives inside std::string concatenation (GCC PR105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)

# Hot-loop code generation for the offline solvers. -fno-math-errno lets sqrt vectorize
# (errno is never read); -fno-trapping-math lets conditional FP code be if-converted into SIMD
# blends (FP exceptions are never enabled). Neither changes IEEE results.
add_library(ts_native INTERFACE)
target_compile_options(ts_native INTERFACE -fno-math-errno -fno-trapping-math)
if(TRACKSETTLE_NATIVE AND NOT TRACKSETTLE_RUNTIME_ONLY)
  target_compile_options(ts_native INTERFACE -march=native)
endif()

find_package(tomlplusplus REQUIRED)
find_package(Catch2 2 REQUIRED)
find_package(SQLite3 REQUIRED)
include(CTest)
include(Catch)

if(NOT TRACKSETTLE_RUNTIME_ONLY)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(NLopt REQUIRED)
  find_package(CLI11 REQUIRED)
  add_subdirectory(offline)
endif()

add_subdirectory(msgs)
add_subdirectory(runtime)
add_subdirectory(tools)
add_subdirectory(tests)
