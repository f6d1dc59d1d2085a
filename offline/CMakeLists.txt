add_subdirectory(common)
add_subdirectory(dem)
add_subdirectory(track)
add_subdirectory(cli)
