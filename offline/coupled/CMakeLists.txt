# DEM-FE interface (walls slaved to FE edge nodes, wall forces to the nodes): the building block
# of the coupled TPSA model.
add_library(ts_coupled STATIC interface.cpp)
target_include_directories(ts_coupled PUBLIC ${PROJECT_SOURCE_DIR}/offline)
target_link_libraries(ts_coupled PUBLIC ts_dem ts_fem PRIVATE ts_warnings ts_native)
