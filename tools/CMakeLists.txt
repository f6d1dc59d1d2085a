# Tools people run: the synthetic traffic publisher (load counts over LCM).
add_executable(tracksettle-traffic traffic/publish.cpp)
target_link_libraries(tracksettle-traffic PRIVATE ts_msgs ts_warnings)
# A tap on the daemon's predictions and status (latency summary for the throughput benchmark).
add_executable(tracksettle-listen traffic/listen.cpp)
target_link_libraries(tracksettle-listen PRIVATE ts_msgs ts_warnings)
