# The offline results database (schema, migrations, reads and writes): written by `sim`, read by `fit --db`.
add_library(ts_results STATIC results_db.cpp)
target_include_directories(ts_results PUBLIC ${PROJECT_SOURCE_DIR}/offline)
target_link_libraries(ts_results PUBLIC SQLite::SQLite3 PRIVATE ts_warnings)
