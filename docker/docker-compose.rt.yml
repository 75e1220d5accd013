# Override for cgroup v1 hosts with realtime group scheduling (/sys/fs/cgroup/cpu/cpu.rt_runtime_us
# exists): there a container's SCHED_FIFO threads may run only for its cpu_rt_runtime, in us per
# CPU in each 1 s period, out of the engine's budget (dockerd --cpu-rt-runtime=950000, as
# scripts/docker-lib.sh starts it; 0 by default, and then FIFO is refused). scripts/docker-demo.sh
# adds this file on such hosts; on cgroup v2 hosts there is no such budget and this file must
# not be used (the engine rejects cpu_rt_runtime).
#
#   docker-compose -f docker/docker-compose.yml -f docker/docker-compose.rt.yml --profile monitor up
#
# The shares sum to the whole 950 ms. The kernel stops a container's FIFO threads for the rest of
# the period once it has spent its share: the plant's share keeps its timer exact; with these,
# the controllers still stall now and then on a 2-core host (docker/README.md, "What was run").
# The logger and the monitor run SCHED_OTHER: no budget is left for them.
version: "3.9"
services:
  plant:
    cpu_rt_runtime: 300000
  observer:
    cpu_rt_runtime: 150000
  controller:
    cpu_rt_runtime: 240000
  controller-standby:
    cpu_rt_runtime: 240000
  # The reference sends one trajectory segment at start and then only waits for the shutdown.
  reference:
    cpu_rt_runtime: 20000
