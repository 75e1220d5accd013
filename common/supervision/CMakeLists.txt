# Hot-swap supervision (docs/failover.md): which controller may write the command stream
# (FailoverPolicy), which command the plant takes and what it applies when none is fresh
# (CommandGate, supervise), how it moves between owners (CommandBlend) and what it measures of
# each move (Handover), when a controller runs its law (LawSchedule), whether a loop ran
# when it said it would (StallWatch), and when a command reader without a DEADLINE must be
# re-created to follow the plant's owner (OwnerFollow). Eigen and the standard library only:
# no DDS, no logging, no clocks (time is passed in).
add_library(skyarm_supervision STATIC failover_policy.cpp command_blend.cpp plant_supervisor.cpp
            stall_watch.cpp handover.cpp law_schedule.cpp owner_follow.cpp)
target_include_directories(skyarm_supervision PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(skyarm_supervision PUBLIC skyarm_dynamics skyarm_stats)
