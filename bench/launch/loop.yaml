# The real distributed loop for the loop-latency benchmark (bench/loop_latency.sh): plant,
# reference, observer, PT-AFTSMC controller in realtime at 1 kHz, plus a probe that records the
# plant's own loop-latency measurement (skyarm/plant/status). No logger: recording is not part
# of the loop. Alone:
#   skyarm launch bench/launch/loop.yaml --domain 80 --out /tmp/loop --set seconds=10
name: loop
grace_period: 5
vars:
  # Realtime execution (docs/realtime.md), set by bench/loop_latency.sh --rt: fifo with the
  # priorities below and locked memory, or other.
  sched_policy: other
  lock_memory: "false"
  # Fast DDS's own threads: 0 = the process's priority (docs/realtime.md); bench/loop_latency.sh
  # --dds-priority sets it here and in the ping-pong alike.
  dds_priority: "0"
  seconds: "60"
  scenario: ${launch_dir}/../../deploy/scenarios/paper.yaml
  profiles: ${launch_dir}/../../deploy/qos/skyarm_profiles.xml
  participant_profile: skyarm_participant
  config_dir: ${launch_dir}/../../deploy/config
  log_level: warn
  plant_log_level: info   # its end-of-run summary line (whole-run loop latency) is info
processes:
  - name: probe
    executable: bench_loop_pingpong
    args: [--role, probe, --out, "${out}/loop.json", --domain, "${domain}", --profiles, "${profiles}",
           --participant-profile, "${participant_profile}"]
  - name: reference
    executable: reference
    args: [--sched-policy, "${sched_policy}", --sched-priority, "46", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, realtime, --domain, "${domain}", --scenario, "${scenario}", --profiles, "${profiles}",
           --participant-profile, "${participant_profile}", --config, "${config_dir}/reference.yaml",
           --log-level, "${log_level}"]
  - name: observer
    executable: observer
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, realtime, --domain, "${domain}", --scenario, "${scenario}", --profiles, "${profiles}",
           --participant-profile, "${participant_profile}", --config, "${config_dir}/observer.yaml",
           --log-level, "${log_level}"]
  - name: controller
    executable: controller
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, realtime, --domain, "${domain}", --scenario, "${scenario}", --profiles, "${profiles}",
           --participant-profile, "${participant_profile}", --config, "${config_dir}/controller.yaml",
           --log-level, "${log_level}", --law, pt-aftsmc]
  # Its exit after `seconds` of (realtime) simulated time ends the run; the probe keeps the
  # last status it received (published every 0.2 s).
  - name: plant
    executable: plant
    start_delay: 0.5
    exit_ends_launch: true
    args: [--sched-policy, "${sched_policy}", --sched-priority, "50", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --mode, realtime, --domain, "${domain}", --scenario, "${scenario}", --profiles, "${profiles}",
           --participant-profile, "${participant_profile}", --config, "${config_dir}/plant.yaml",
           --log-level, "${plant_log_level}", --duration, "${seconds}"]
