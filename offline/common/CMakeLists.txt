add_library(ts_common STATIC input.cpp csv.cpp vtk.cpp progress.cpp svg_plot.cpp checkpoint.cpp time_function.cpp stage_runner.cpp)
target_include_directories(ts_common PUBLIC ${PROJECT_SOURCE_DIR}/offline)
target_link_libraries(ts_common PUBLIC tomlplusplus::tomlplusplus PRIVATE ts_warnings)
