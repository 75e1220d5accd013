# common/supervision: failover policy and command blend, driven by events and time, no processes.
skyarm_add_test(supervision_unit_test SOURCES failover_policy_test.cpp command_blend_test.cpp
                LIBS skyarm_supervision LABELS unit TIMEOUT 30)
