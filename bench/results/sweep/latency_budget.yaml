# Monitor config fragment written by `skyarm sweep` (tools/skyarm/sweep.h).
# The latency budget: the largest one-way delay injected on the roundtrip link at which every promise held
# (the monitor's all_held; the logger's strict bands only where no monitor ran) in this and every smaller row.
# Launch file `demo.yaml`, link `roundtrip` (netem `delay=<d>ms` on: plant, controller), scenario of the launch file, duration 12.000000 s. Started 2026-12-17 22:43:24 UTC; load average 0.40 1.06 1.38 at the start, 2.27 1.82 1.62 at the end (2-core VM shared with other builds).
# compensation off (the paper's law): none (the promise broke at the smallest delay)
# compensation on: 10 ms
# Only the compensated controller has a budget: use it with compensation.enabled: true.
monitor:
  latency_budget_s: 0.01
