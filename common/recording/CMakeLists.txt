# What the logger, the bridge and the tools share about recordings (DDS, no component code):
# skyarm_recording: the pass-through (raw bytes) types of every topic and the per-topic MCAP
# schemas; skyarm_loop_records: rebuilding the simulator's outputs (CSV, metrics, figures'
# data) from a run's samples (the logger and `skyarm export`).
add_library(skyarm_recording STATIC raw_topic.cpp recorder_schemas.cpp)
target_include_directories(skyarm_recording PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_recording PUBLIC skyarm_runtime skyarm_mcap_schemas)
add_library(skyarm_loop_records STATIC loop_records.cpp)
target_link_libraries(skyarm_loop_records PUBLIC skyarm_recording skyarm_convert skyarm_sim skyarm_config
                      skyarm_control)
