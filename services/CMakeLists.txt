add_subdirectory(cranectl)
