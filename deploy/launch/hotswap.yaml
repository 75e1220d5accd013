# Hot swap (docs/failover.md): the paper's scenario with THREE controllers side by side, every process
# on this host, realtime, over Fast DDS on loopback. The plant's command reader is EXCLUSIVE:
# it applies the strongest live controller (FTSMC at strength 30 here); AFTSMC (20) and
# PT-AFTSMC (10) run in shadow mode (computing and adapting on the same inputs). They run other
# laws than the owner, so they withhold their commands until the owner has been silent for
# realtime.takeover_confirm (20 ms) or a switch makes one the strongest; the plant blends every
# owner change over hotswap.blend_time (40 ms). docs/failover.md. While it runs:
#
#   build/bin/skyarm launch deploy/launch/hotswap.yaml --out out/hotswap [--domain N]
#   build/bin/skyarm switch controller/pt-aftsmc [--domain N]    # bumpless switch, measured
#   build/bin/skyarm topic echo skyarm/plant/status [--domain N]  # owner, last_switch_*
#   kill -KILL <pid of the active controller>    # failover to the strongest standby after
#                                                # the confirmation time (another law)
#
# (killing a process ends a launch: the launcher treats an unexpected exit as a failure and
# stops the others; the failover tests start the processes one by one instead:
# tests/e2e/hotswap_test.cpp). `--set controller_config=<a copy of controller.yaml with
# controller.shadow: false>` starts the standbys without shadow mode, for comparison. The plant logs and summarises every owner change (switch time, gap,
# command jump against the typical step change).
name: hotswap
grace_period: 5
vars:
  # Realtime execution (docs/realtime.md): the loop's processes run SCHED_FIFO with the
  # priorities below and locked memory where they may (root, or RLIMIT_RTPRIO and
  # RLIMIT_MEMLOCK); elsewhere each says so in one warning and runs as it would without.
  # --set sched_policy=other --set lock_memory=false turns it off.
  sched_policy: fifo
  lock_memory: "true"
  # Fast DDS's own threads (its event thread restarts a deadline timer per sample written):
  # 0 = the process's priority, like every other thread. --set dds_priority=40 puts them below
  # the loop and keeps the threads that deliver the loop's samples at the process's: 3-22 % less
  # CPU for the loop here, and no better latency (docs/realtime.md, "Fast DDS's own threads").
  dds_priority: "0"
  out: ${launch_dir}/../../out/hotswap
  scenario: ${launch_dir}/../scenarios/paper.yaml
  profiles: ${launch_dir}/../qos/skyarm_profiles.xml
  participant_profile: skyarm_participant
  # The recorder on UDPv4 only: its readers have data-sharing off, and such a reader on shared
  # memory + UDPv4 gets every sample twice, which costs 1.55x the CPU (bench/RESULTS.md,
  # "Recorder"). Realtime only: see docs/decisions.md for why lockstep.yaml does not.
  recorder_participant_profile: skyarm_participant_recorder
  config_dir: ${launch_dir}/../config
  mode: realtime
  startup_timeout: "30"
  log_level: info
  controller_config: ${launch_dir}/../config/controller.yaml
processes:
  # Readers first, so nothing the plant publishes is missed; the plant waits for its readers
  # anyway (startup requirements), the delays only keep the start-up log readable.
  - name: logger
    executable: logger
    args: [--sched-policy, "${sched_policy}", --sched-priority, "20", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${recorder_participant_profile}",
           --config, "${config_dir}/logger.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}", --out, "${out}"]
    exit_ends_launch: true
  - name: reference
    executable: reference
    args: [--sched-policy, "${sched_policy}", --sched-priority, "46", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/reference.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}"]
  - name: observer
    executable: observer
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/observer.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}"]
  - name: ftsmc
    executable: controller
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${controller_config}", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}", --law, ftsmc, --id, controller/ftsmc, --strength, "30"]
  - name: aftsmc
    executable: controller
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${controller_config}", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}", --law, aftsmc, --id, controller/aftsmc, --strength, "20"]
  - name: pt-aftsmc
    executable: controller
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${controller_config}", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}", --law, pt-aftsmc, --id, controller/pt-aftsmc, --strength, "10"]
  - name: plant
    executable: plant
    start_delay: 0.5
    # The run ends with the plant (SIM_SHUTDOWN). Every other process then has 90 s to write
    # its outputs (the logger's figures: up to ~30 s on a loaded 2-core VM) and exit on its own;
    # one still running after that missed the end of the run or hangs at exit (seen with
    # secured participants in Fast DDS 2.9.1): it is stopped and the launch fails naming it.
    others_exit_within: 90
    args: [--sched-policy, "${sched_policy}", --sched-priority, "50", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/plant.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}"]
