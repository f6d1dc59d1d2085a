# Calibrator: fits the runtime's laws (runtime/laws) to lab curves and coupled-model results.
add_library(ts_calibrate STATIC data.cpp fit.cpp hull.cpp regime.cpp holdout.cpp campaign.cpp report.cpp plots.cpp)
target_include_directories(ts_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(ts_calibrate PUBLIC ts_laws ts_runtime Eigen3::Eigen NLopt::nlopt SQLite::SQLite3 ts_common ts_results
  # Eigen objects cross this library boundary: every user must see the same -march (alignment).
  ts_native PRIVATE ts_warnings)
target_compile_definitions(ts_calibrate PRIVATE TRACKSETTLE_VERSION="${TRACKSETTLE_VERSION}")
# GCC 12 reports a false "maybe uninitialized" inside its own AVX-512 intrinsics when Eigen's
# products are inlined with -march=native (the warning names avx512fintrin.h, not our code).
target_compile_options(ts_calibrate PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
