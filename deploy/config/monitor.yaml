# Guarantee monitor defaults (components/monitor/node.h; the checks: common/monitor/monitor.h).
# Tolerances are MEASURED on the shared 2-core VM (load average 15-20 from parallel builds),
# realtime paper scenario, PT-AFTSMC, monitor on loopback (runs of 20 s and 11 s):
#   observer ||delta - delta_hat|| after Tc1, matched by seq: raw p50 1.0e-3, p99 3.2e-3 to
#     5.1e-3, max 6.8e-3 to 1.7e-2; 20 ms-persistent worst 1.0e-3. (The old 0.023 came from
#     stale-filled logger rows; matched by seq the observer is ~10x better.)
#   tracking ||eta - eta_d|| after Tc2 + Tc3: raw p50 1.0e-3 to 1.4e-3, p99 4.3e-3 to 1.35e-2,
#     max 4.3e-3 to 1.4e-2; 20 ms-persistent worst 4.1e-3 to 1.4e-2.
#   starved host (timer lateness p99 34 ms, 101 skipped ticks): tracking 2.08 sustained,
#     observer 0.05 -> broken, cause latency (deadline misses in the window): correct.
#   15 ms injected on the plant and the controller: the loop diverges (non-finite) in 0.1 s.
# So: observer 0.05 (3x the worst raw value seen, 50x the persistent one), tracking 0.1 (7x
# the worst seen); the paper's band (1e-2 per coordinate) is not met by every sample here.
monitor:
  # ||delta - delta_hat|| after t0 + Tc1, delta from the truth topic matched by sequence; a
  # check value is the smallest error over the last observer_persistence_s.
  observer_tolerance: 0.05
  observer_persistence_s: 0.02
  # ||eta - eta_d(t)|| (2-norm over the 8 coordinates) after t0 + Tc2 + Tc3; a check value is
  # the smallest error over the last tracking_persistence_s (a violation must last that long).
  tracking_tolerance: 0.1
  tracking_persistence_s: 0.02
  latency_budget_s: 0.002     # bench/results/sweep/latency_budget.yaml (skyarm sweep, roundtrip link)
  latency_quantile: 0.9       # window quantile of each link's latency compared with the budget
  window_s: 0.5               # cause attribution looks this far back from a broken check
  window_misses: 1            # deadline misses in the window that mean "latency"
  start_timeout_s: 10.0       # from the monitor's start; components discover each other in ~1-3 s
  required_topics: [state, estimate, reference, command]
  deadline_period_s: 0.005    # = the DEADLINE QoS of deploy/qos/skyarm_profiles.xml
  clear_after_s: 0.05         # samples flowing this long with no miss clear a deadline alarm
  infer_deadline_misses: false  # true offline (skyarm recheck): misses from arrival gaps
  max_reference_gap_s: 0.02
  max_rate_dt_s: 0.02
node:
  source_id: monitor
