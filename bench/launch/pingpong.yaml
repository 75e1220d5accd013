# The loop-latency baseline (bench/loop_pingpong.cpp): bare Fast DDS through the SkyArm loop's
# hops, with its types, its XML profiles and its participant profile. Run by
# bench/loop_latency.sh; alone:
#   skyarm launch bench/launch/pingpong.yaml --domain 86 --out /tmp/pp --set seconds=10
name: pingpong
grace_period: 3
vars:
  hops: "3"
  handoff: "false"   # true: relays latch in the listener and publish from a loop thread
  seconds: "60"
  result: baseline.json
  profiles: ${launch_dir}/../../deploy/qos/skyarm_profiles.xml
  participant_profile: skyarm_participant
  # Realtime execution, as in bench/launch/loop.yaml (docs/realtime.md): fifo or other.
  sched_policy: other
  lock_memory: "false"
  # Fast DDS's own threads: 0 = the process's priority (docs/realtime.md); bench/loop_latency.sh
  # --dds-priority sets it here and in the ping-pong alike.
  dds_priority: "0"
processes:
  - name: observer
    executable: bench_loop_pingpong
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --role, observer, "--handoff=${handoff}", --domain, "${domain}", --profiles, "${profiles}",
           --participant-profile, "${participant_profile}"]
  - name: controller
    executable: bench_loop_pingpong
    args: [--sched-policy, "${sched_policy}", --sched-priority, "48", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --role, controller, "--handoff=${handoff}", --hops, "${hops}", --domain, "${domain}", --profiles, "${profiles}",
           --participant-profile, "${participant_profile}"]
  - name: plant
    executable: bench_loop_pingpong
    args: [--sched-policy, "${sched_policy}", --sched-priority, "50", --sched-dds-priority, "${dds_priority}", "--lock-memory=${lock_memory}",
           --role, plant, --hops, "${hops}", --duration, "${seconds}", --out, "${out}/${result}",
           --domain, "${domain}", --profiles, "${profiles}", --participant-profile, "${participant_profile}"]
    exit_ends_launch: true
    start_delay: 0.5
