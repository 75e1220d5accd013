# Monitor config fragment written by `skyarm sweep` (tools/skyarm/sweep.h).
# The latency budget: the largest one-way delay injected on the roundtrip link at which every promise held
# (the monitor's all_held; the logger's strict bands only where no monitor ran) in this and every smaller row.
# Launch file `demo.yaml`, link `roundtrip` (netem `delay=<d>ms` on: plant, controller), scenario of the launch file, duration 12.000000 s. Started 2026-12-18 06:49:36 UTC; load average 0.38 0.90 1.08 at the start, 1.15 1.35 1.23 at the end (2-core VM shared with other builds).
# compensation off (the paper's law): 0 ms
# compensation on: 10 ms
# No positive budget: the monitor keeps its configured latency_budget_s.
