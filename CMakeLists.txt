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
set(TRACKSETTLE_ARCH "auto" CACHE STRING
  "Instruction set of the offline code: auto (x86-64-v3 where this CPU runs it, else the compiler's default), native, none, or a -march value")
# TRACKSETTLE_NATIVE (ON by default until 2026-12-22) is replaced by TRACKSETTLE_ARCH=native: a
# build directory configured before keeps its cached ON, which would silently keep -march=native.
if(DEFINED CACHE{TRACKSETTLE_NATIVE})
  message(WARNING "TRACKSETTLE_NATIVE=${TRACKSETTLE_NATIVE} is no longer read and is dropped from the cache: "
                  "use -DTRACKSETTLE_ARCH=native for -march=native (results then differ between CPU models)")
  unset(TRACKSETTLE_NATIVE CACHE)
endif()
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
# One fixed instruction set, not -march=native: a simulation's trajectory is chaotic, so the last
# bit of a sum decides which contacts form, and -march=native picks a different vector width,
# tuning and FMA use on each CPU model. With it, the same sample seed reached its unit weight on
# one machine and missed it by 7 % on another (6 tests failed), and a checkpoint resumed on
# another CPU model would not go on bit for bit. x86-64-v3 (AVX2, FMA: Intel since Haswell, AMD
# since Excavator and Zen) gives the same results on every such machine with the same compiler
# and libraries (Debian 12's) and keeps the hot loops' vector code, ~5 % slower than -march=native
# on an AVX-512 CPU (docs/tpsa.md, Speed).
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  if(TRACKSETTLE_ARCH STREQUAL "auto")
    set(_ts_march "")
    if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT CMAKE_CROSSCOMPILING)
      # (__builtin_cpu_supports("x86-64-v3"): GCC 12, Debian 12's compiler; clang from 18.)
      try_run(_ts_v3_run _ts_v3_compiled ${CMAKE_BINARY_DIR}/arch_check ${PROJECT_SOURCE_DIR}/tools/cmake/x86_64_v3_check.cpp
              COMPILE_DEFINITIONS -march=x86-64-v3)
      if(_ts_v3_compiled AND _ts_v3_run EQUAL 0)
        set(_ts_march x86-64-v3)
      elseif(NOT _ts_v3_compiled)
        message(WARNING "tracksettle: the x86-64-v3 check did not compile with ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}: "
                        "the offline code is built for the compiler's default instruction set (slower, and its trajectories "
                        "differ from an x86-64-v3 build's); set -DTRACKSETTLE_ARCH=x86-64-v3 if this CPU has AVX2 and FMA")
      else()
        message(WARNING "tracksettle: this CPU does not run x86-64-v3 code (AVX2, FMA): the offline code is built for the "
                        "compiler's default instruction set (slower, and its trajectories differ from an x86-64-v3 build's)")
      endif()
    endif()
  elseif(TRACKSETTLE_ARCH STREQUAL "none")
    set(_ts_march "")
  else()
    set(_ts_march ${TRACKSETTLE_ARCH})
  endif()
  if(_ts_march)
    target_compile_options(ts_native INTERFACE -march=${_ts_march})
    message(STATUS "tracksettle: offline code built for -march=${_ts_march}")
  else()
    message(STATUS "tracksettle: offline code built for the compiler's default instruction set (slower)")
  endif()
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
