add_subdirectory(skyarm)
