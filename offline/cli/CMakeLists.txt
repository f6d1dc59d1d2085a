add_executable(tracksettle-offline main.cpp dem_command.cpp sample_command.cpp fit_command.cpp fem_command.cpp sim_command.cpp campaign_command.cpp checkpoint_flags.cpp)
target_link_libraries(tracksettle-offline PRIVATE ts_dem ts_track ts_calibrate ts_fem ts_sim ts_campaign CLI11::CLI11 ts_warnings ts_native)
target_compile_definitions(tracksettle-offline PRIVATE TRACKSETTLE_VERSION="${TRACKSETTLE_VERSION}")
