# The paper's scenario in LOCKSTEP (docs/architecture.md, "Modes"): the plant publishes state k and
# waits for the command computed from it; the observer and the controller act on matching
# sequence numbers. Deterministic, faster than real time, and it must reproduce the in-process
# simulator's trajectory (the logger's --exact-csv writes every record with 17 significant
# digits for that comparison). Alone:
#
#   build/bin/skyarm launch deploy/launch/lockstep.yaml --out out/lockstep [--domain N]
#       [--set law=ftsmc]
#
# The plant runs the scenario's duration, publishes SIM_SHUTDOWN and exits; the logger's exit
# (after writing) ends the launch.
name: lockstep
grace_period: 5
vars:
  out: ${launch_dir}/../../out/lockstep
  scenario: ${launch_dir}/../scenarios/paper.yaml
  profiles: ${launch_dir}/../qos/skyarm_profiles.xml
  participant_profile: skyarm_participant
  config_dir: ${launch_dir}/../config
  law: pt-aftsmc
  mode: lockstep
  startup_timeout: "30"
  log_level: info
processes:
  - name: logger
    executable: logger
    args: [--mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/logger.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}", --out, "${out}", --exact-csv, "${out}/${law}.exact.csv",
           --mcap, "${out}/run.mcap"]
    exit_ends_launch: true
  # The guarantee monitor (components/monitor/node.h): deadline misses, link latency, the
  # observer's and PT-AFTSMC's promises; alarms on skyarm/monitor/alarm; it exits on the
  # plant's SIM_SHUTDOWN and writes its report.
  - name: monitor
    executable: monitor
    args: [--mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/monitor.yaml", --log-level, "${log_level}",
           --report, "${out}/monitor_report.json"]
  - name: reference
    executable: reference
    args: [--mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/reference.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}"]
  - name: observer
    executable: observer
    args: [--mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${config_dir}/observer.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}"]
  - name: controller
    executable: controller
    args: [--mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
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
    args: [--mode, "${mode}", --domain, "${domain}", --scenario, "${scenario}",
           --profiles, "${profiles}", --participant-profile, "${participant_profile}",
           --config, "${launch_dir}/lockstep_plant.yaml", --startup-timeout, "${startup_timeout}",
           --log-level, "${log_level}"]
