# The coupled DEM-FEM model of the TPSA test (`tracksettle-offline sim`).
add_library(ts_sim STATIC track_config.cpp tpsa_model.cpp tpsa_run.cpp)
target_include_directories(ts_sim PUBLIC ${PROJECT_SOURCE_DIR}/offline)
target_link_libraries(ts_sim PUBLIC ts_coupled ts_dem ts_fem ts_results ts_common PRIVATE ts_warnings ts_native)
target_compile_definitions(ts_sim PRIVATE TRACKSETTLE_VERSION="${TRACKSETTLE_VERSION}")
