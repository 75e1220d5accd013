# common/config's strict YAML reader (component configs, the monitor config, launch files): no DDS.
skyarm_add_test(config_yaml_reader_test SOURCES yaml_reader_test.cpp LIBS skyarm_config LABELS unit TIMEOUT 60)
