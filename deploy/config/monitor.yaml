# Guarantee monitor defaults (components/monitor/node.h; the rules: docs/monitor.md; the checks:
# common/monitor/monitor.h). The built-in defaults of MonitorConfig are these values, so
# `skyarm recheck` without a configuration checks as the demo's live monitor does.
monitor:
  # Level 1, the verdict: the paper's band, raw, every check after the deadline (as the
  # recorder's summary.json). The band comes from the contracts (ObserverStatus.band,
  # ControllerStatus.tracking_band, i.e. the scenario's metrics bands); these are used only
  # when a contract carries none.
  observer_band: 0.01          # on ||delta - delta_hat|| (or ||S|| without a truth topic)
  tracking_band: 0.01          # on max_i |eta_i - eta_d,i| (m or rad)
  # Level 2, "degraded" vs "lost": the operational tolerance on the value that persisted for
  # *_persistence_s (the smallest over that window of sim time). Measured on the shared 2-core
  # VM (load average 15-20), realtime paper scenario, PT-AFTSMC: observer raw p99 3-5e-3, max
  # up to 1.7e-2; tracking raw p99 up to 1.35e-2; a starved host (timer lateness p99 34 ms)
  # reaches 2.08 sustained. So a loaded host can leave the paper's band (degraded) while the
  # loop is still sound; lost means the loop is not.
  observer_operational_tolerance: 0.05
  observer_persistence_s: 0.02
  tracking_operational_tolerance: 0.1
  tracking_persistence_s: 0.02
  # The latest sweep (bench/results/sweep/sweep.md, roundtrip link) gives the paper's law no
  # budget (its residual is 1.7e-2 at 0 ms, 4.3e-3 at 1 ms, 2.5e-2 at 2 ms) and the compensated
  # controller 10 ms; 2 ms is where the law's residual starts to grow with the latency.
  latency_budget_s: 0.002
  latency_quantile: 0.9       # window quantile of each link's latency compared with the budget
  window_s: 0.5               # cause attribution looks this far back from a broken check
  window_misses: 1            # deadline misses in the window that make a cause
  start_timeout_s: 10.0       # from the monitor's start; components discover each other in ~1-3 s
  required_topics: [state, estimate, reference, command]
  deadline_period_s: 0.005    # = the DEADLINE QoS of deploy/qos/skyarm_profiles.xml: a miss is this much silence on arrival
  clear_after_s: 0.05         # samples flowing this long with no miss clear a deadline alarm
  max_rate_dt_s: 0.02
node:
  source_id: monitor
