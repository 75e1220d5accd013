# YAML scenario files <-> sim::Scenario, strict: every error is a ConfigError(file, key, problem);
# config_file.h: the checked file reading every configuration reader uses; yaml_reader.h: the strict
# reader by key of component configs, the monitor config and launch files.
# effective_config.h: the flat configuration every process publishes, its fingerprint and diff.
add_library(skyarm_config STATIC scenario_loader.cpp config_file.cpp yaml_reader.cpp effective_config.cpp)
target_include_directories(skyarm_config PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_config PUBLIC skyarm_sim yaml-cpp)
