# common/monitor: every rule of the guarantee monitor on synthetic streams (no DDS).
skyarm_add_test(monitor_unit_test SOURCES monitor_test.cpp LIBS skyarm_monitor LABELS unit TIMEOUT 60)
