# FE subgrade: explicit plane-strain Q4 (B-bar) with Mohr-Coulomb, dashpots, static stage.
add_library(ts_fem STATIC material.cpp model.cpp case.cpp)
target_include_directories(ts_fem PUBLIC ${PROJECT_SOURCE_DIR}/offline)
target_link_libraries(ts_fem PUBLIC ts_common OpenMP::OpenMP_CXX PRIVATE ts_warnings ts_native)
