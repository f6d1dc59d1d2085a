# The embedded settlement runtime. Needs only LCM, SQLite and toml++ (and Catch2 for tests):
# no Eigen, NLopt, OpenMP or MPI, so it builds alone with -DTRACKSETTLE_RUNTIME_ONLY=ON.

# Settlement and breakage laws, shared with the calibrator.
add_library(ts_laws STATIC laws/laws.cpp laws/factors.cpp)
target_include_directories(ts_laws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ts_laws PRIVATE ts_warnings)

# libsodium (Debian's libsodium-dev) for the HMAC-SHA256 of authenticated messages (auth.hpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
add_library(ts_runtime STATIC engine.cpp posterior.cpp decode.cpp store.cpp config.cpp udpm.cpp calibration_factors.cpp
  auth.cpp)
target_include_directories(ts_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ts_runtime PUBLIC ts_laws ts_msgs SQLite::SQLite3 tomlplusplus::tomlplusplus PkgConfig::SODIUM
  PRIVATE ts_warnings)

add_executable(tracksettle-runtime main.cpp)
target_link_libraries(tracksettle-runtime PRIVATE ts_runtime ts_warnings)
