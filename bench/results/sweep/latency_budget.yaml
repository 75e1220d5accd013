# Monitor config fragment written by `skyarm sweep` (tools/skyarm/sweep.h).
# The latency budget: the largest one-way delay injected on the roundtrip link at which every promise held
# (the monitor's all_held; the logger's strict bands only where no monitor ran) in this and every smaller row.
# Launch file `demo.yaml`, link `roundtrip` (netem `delay=<d>ms` on: plant, controller), scenario of the launch file, duration 12.000000 s. Started 2026-12-15 20:12:55 UTC; load average 1.67 2.87 2.37 at the start, 7.10 4.67 3.14 at the end (2-core VM shared with other builds).
# compensation off (the paper's law): 2 ms
# compensation on: 10 ms
monitor:
  latency_budget_s: 0.002
