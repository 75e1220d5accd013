# MCAP info/export libraries (used by the skyarm tool).
add_subdirectory(mcap)
add_subdirectory(skyarm)
