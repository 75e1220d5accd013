# Unit tests of the observer, the adaptive gain and the three control laws (docs/algorithm.md §3-§6).
skyarm_add_test(control_params_test SOURCES params_test.cpp LIBS skyarm_control LABELS unit)
skyarm_add_test(control_functions_test SOURCES functions_test.cpp LIBS skyarm_control LABELS unit)
skyarm_add_test(control_adaptive_gain_test SOURCES adaptive_gain_test.cpp LIBS skyarm_control
                LABELS unit)
skyarm_add_test(control_controllers_test SOURCES controllers_test.cpp LIBS skyarm_control
                LABELS unit)
skyarm_add_test(control_observer_test SOURCES observer_test.cpp LIBS skyarm_control LABELS unit)
skyarm_add_test(control_no_allocation_test SOURCES no_allocation_test.cpp LIBS skyarm_control
                LABELS unit)
skyarm_add_test(control_latency_compensation_test SOURCES latency_compensation_test.cpp LIBS skyarm_control LABELS unit)
