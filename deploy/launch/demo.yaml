# The paper's scenario (docs/algorithm.md §2) as a distributed system: every process on this host,
# realtime (the plant on a 1 kHz absolute-deadline timer), over Fast DDS on loopback. The
# logger records what the processes published and writes the same outputs as `skyarm sim`
# (<out>/<law>.csv, summary.json, scenario.yaml, plots). Run by scripts/demo.sh; alone:
#
#   build/bin/skyarm launch deploy/launch/demo.yaml --out out/distributed [--domain N]
#       [--set law=aftsmc] [--set participant_profile=skyarm_participant_udp]
#       [--set bridge=true [--set bridge_port=8765]]   # live Foxglove view (docs/bridge.md)
#
# The plant runs the scenario's duration, publishes SIM_SHUTDOWN and exits; the logger then
# writes its outputs (and the MCAP recording of every topic, <out>/run.mcap) and its exit ends
# the launch (the others are stopped). Ctrl-C stops everything: each process gets grace_period
# (5 s) between SIGTERM and SIGKILL, the logger its stop_grace (60 s) to write every output.
name: demo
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
  out: ${launch_dir}/../../out/distributed
  scenario: ${launch_dir}/../scenarios/paper.yaml
  profiles: ${launch_dir}/../qos/skyarm_profiles.xml
  participant_profile: skyarm_participant
  # The recorder on UDPv4 only: its readers have data-sharing off, and such a reader on shared
  # memory + UDPv4 gets every sample twice, which costs 1.55x the CPU (bench/RESULTS.md,
  # "Recorder"); with 4 MiB receive buffers, so that a moment without CPU queues samples
  # instead of dropping them (deploy/qos/skyarm_profiles.xml). Realtime only: see
  # docs/decisions.md for why lockstep.yaml does not.
  recorder_participant_profile: skyarm_participant_recorder
  # The monitor too: its readers have data-sharing off for the same reason (they copy every
  # sample as it arrives; with data-sharing a loaded host lost a third of the states to the
  # writer's keep-last-1 pool), and on UDPv4 only each sample arrives once (bench/RESULTS.md,
  # "Demo CPU").
  monitor_participant_profile: skyarm_participant_recorder
  config_dir: ${launch_dir}/../config
  law: pt-aftsmc
  mode: realtime
  startup_timeout: "30"
  log_level: info
  # The Foxglove WebSocket bridge (components/bridge/node.h): off unless --set bridge=true.
  bridge: "false"
  bridge_port: "8765"
  bridge_address: 127.0.0.1
  # The plant's first step waits for every reader of the state (observer, controller, logger,
  # monitor) and of the truth (logger, monitor): the recording and the monitor's checks start
  # at step 0. A launch without the logger or the monitor lowers these.
  min_state_readers: "4"
  min_truth_readers: "2"
processes:
  # Readers first, so nothing the plant publishes is missed; the plant waits for its readers
  # anyway (startup requirements), the delays only keep the start-up log readable.
  - name: logger
    executable: logger
    args: [--sched-policy, "${sched_policy}", --sched-priority, "20", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${recorder_participant_profile}",
           --config, "${config_dir}/logger.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}", --out, "${out}", --mcap, "${out}/run.mcap"]
    exit_ends_launch: true
    # On Ctrl-C the logger closes the MCAP, then writes the CSV, summary.json and the figures
    # (a matplotlib run: 19 s at a load average of 17 on the shared 2-core VM, over 30 s at
    # 20+); it gets up to 60 s before SIGKILL.
    stop_grace: 60
  # The guarantee monitor (components/monitor/node.h): deadline misses, link latency, the
  # observer's and PT-AFTSMC's promises; alarms on skyarm/monitor/alarm; it exits on the
  # plant's SIM_SHUTDOWN and writes its report.
  - name: monitor
    executable: monitor
    args: [--sched-policy, "${sched_policy}", --sched-priority, "30", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${monitor_participant_profile}",
           --config, "${config_dir}/monitor.yaml", --log-level, "${log_level}",
           --report, "${out}/monitor_report.json"]
  # Optional: the live view. UDPv4 only, like the recorder (its readers have data-sharing off).
  - name: bridge
    executable: bridge
    enabled: "${bridge}"
    args: [--domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${recorder_participant_profile}",
           --config, "${config_dir}/bridge.yaml", --log-level, "${log_level}",
           --address, "${bridge_address}", --port, "${bridge_port}"]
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
  - name: controller
    executable: controller
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/controller.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}", --law, "${law}"]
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
           --log-level, "${log_level}",
           --min-state-readers, "${min_state_readers}", --min-truth-readers, "${min_truth_readers}"]
