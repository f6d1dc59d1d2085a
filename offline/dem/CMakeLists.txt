add_library(ts_dem STATIC discs.cpp walls.cpp neighbor.cpp world.cpp world_neighbors.cpp world_domain.cpp world_forces.cpp world_integrate.cpp world_parameters.cpp world_diagnostics.cpp checkpoint.cpp clumps.cpp servo.cpp loads.cpp scene.cpp output.cpp picture.cpp run.cpp)
target_include_directories(ts_dem PUBLIC ${PROJECT_SOURCE_DIR}/offline)
target_link_libraries(ts_dem PUBLIC ts_common OpenMP::OpenMP_CXX PRIVATE ts_warnings ts_native)
