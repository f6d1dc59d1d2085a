add_library(ts_track STATIC grains.cpp level_placement.cpp sample.cpp sample_config.cpp sample_write.cpp)
target_include_directories(ts_track PUBLIC ${PROJECT_SOURCE_DIR}/offline)
target_link_libraries(ts_track PUBLIC ts_dem ts_common PRIVATE ts_warnings ts_native)
