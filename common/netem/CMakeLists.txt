# Latency injection: the netem transport decorator (Fast DDS ChainingTransport over UDPv4), its
# spec-string parser and the QoS hook that makes a participant use it. No spdlog: the caller
# passes a log callback.
add_library(skyarm_netem STATIC netem_config.cpp netem_transport.cpp latency_injection.cpp)
target_include_directories(skyarm_netem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_netem PUBLIC fastrtps Threads::Threads)
target_link_libraries(skyarm_netem PRIVATE skyarm_config)  # config::parse_boolean: reorder=
