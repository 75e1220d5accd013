# Layer 3, the runtime: participants and QoS from the XML profiles, typed readers/writers,
# clocks and the periodic timer, signals, logging, the component CLI (YAML configs: common/config).
add_library(skyarm_runtime STATIC
  participant.cpp startup.cpp clock.cpp shutdown.cpp logging.cpp
  app.cpp topics.cpp scheduling.cpp config_consensus.cpp
  security.cpp decimate_filter.cpp contract_filter.cpp)
target_include_directories(skyarm_runtime PUBLIC ${PROJECT_SOURCE_DIR})
find_package(OpenSSL REQUIRED)  # security.cpp: keystore checks (libcrypto)
target_link_libraries(skyarm_runtime PRIVATE OpenSSL::Crypto)
target_link_libraries(skyarm_runtime PUBLIC
  skyarm_msgs skyarm_config skyarm_netem skyarm_stats spdlog::spdlog yaml-cpp CLI11::CLI11 Threads::Threads)
target_compile_definitions(skyarm_runtime PRIVATE
  SKYARM_DEFAULT_PROFILES="${PROJECT_SOURCE_DIR}/deploy/qos/skyarm_profiles.xml"
  SKYARM_DEFAULT_SCENARIO="${PROJECT_SOURCE_DIR}/deploy/scenarios/paper.yaml"
  SKYARM_DEFAULT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/deploy/config")
