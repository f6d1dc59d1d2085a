# Tools people run: the synthetic traffic publisher (load counts over LCM).
add_executable(tracksettle-traffic traffic/publish.cpp)
target_link_libraries(tracksettle-traffic PRIVATE ts_msgs ts_warnings)
