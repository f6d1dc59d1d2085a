# Tools people run: the synthetic traffic publisher (load counts over LCM).
add_executable(tracksettle-traffic traffic/publish.cpp)
target_link_libraries(tracksettle-traffic PRIVATE ts_traffic ts_msgs ts_warnings)
# A tap on the daemon's predictions and status (latency summary for the throughput benchmark).
add_executable(tracksettle-listen traffic/listen.cpp)
target_link_libraries(tracksettle-listen PRIVATE ts_msgs ts_warnings)

# Read-only planning on the runtime's database: the shared library (reader, forecasts from the
# runtime's own rules, schedule, output tables) and the planner's command line.
add_library(ts_planning STATIC planning/line_db.cpp planning/forecast.cpp planning/timefmt.cpp
  planning/table.cpp planning/schedule.cpp)
target_include_directories(ts_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/planning)
target_link_libraries(ts_planning PUBLIC ts_runtime SQLite::SQLite3 PRIVATE ts_warnings)
# Timetable traffic (train types, wayside stations, counter restarts) and CSV replay.
add_library(ts_traffic STATIC traffic/timetable.cpp)
target_include_directories(ts_traffic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/traffic)
target_link_libraries(ts_traffic PUBLIC ts_planning tomlplusplus::tomlplusplus PRIVATE ts_warnings)
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  add_library(ts_plan_cmds STATIC plan/context.cpp plan/due.cpp plan/segment.cpp plan/whatif.cpp
    plan/schedule_cmd.cpp plan/tamped.cpp)
  target_link_libraries(ts_plan_cmds PUBLIC ts_planning ts_msgs PRIVATE ts_warnings)
  add_executable(tracksettle-plan plan/main.cpp)
  target_link_libraries(tracksettle-plan PRIVATE ts_plan_cmds CLI11::CLI11 ts_warnings)
endif()
if(NOT TRACKSETTLE_RUNTIME_ONLY)
  # The line report (self-contained HTML with inline SVG).
  add_library(ts_report STATIC report/report.cpp report/svg.cpp)
  target_include_directories(ts_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/report)
  target_link_libraries(ts_report PUBLIC ts_planning PRIVATE ts_warnings)
  add_executable(tracksettle-report report/main.cpp)
  target_link_libraries(tracksettle-report PRIVATE ts_report CLI11::CLI11 ts_warnings)
endif()
