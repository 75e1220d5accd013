# common/stats: the latency histogram the runtime, the monitor core and the tools share.
skyarm_add_test(stats_unit_test SOURCES latency_histogram_test.cpp LIBS skyarm_stats LABELS unit TIMEOUT 30)
