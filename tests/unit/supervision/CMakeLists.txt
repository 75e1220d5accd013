# common/supervision: failover policy, the plant's command gate and modes, command blend,
# handover, law schedule, stall watch, owner follow, driven by events and time, no processes.
skyarm_add_test(supervision_unit_test SOURCES failover_policy_test.cpp command_blend_test.cpp
                plant_supervisor_test.cpp stall_watch_test.cpp handover_test.cpp
                law_schedule_test.cpp owner_follow_test.cpp
                LIBS skyarm_supervision LABELS unit TIMEOUT 30)
