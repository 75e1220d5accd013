# `skyarm verify`'s batch engine: distributions, per-run seeding, the ordered thread pool,
# shard/merge, the report and the worst-case search (docs/verification.md). No DDS.
find_package(Threads REQUIRED)
add_library(skyarm_verify STATIC config.cpp engine.cpp report.cpp)
target_include_directories(skyarm_verify PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_verify PUBLIC skyarm_config skyarm_sim yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
