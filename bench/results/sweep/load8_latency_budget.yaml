# Monitor config fragment written by `skyarm sweep` (tools/skyarm/sweep.h).
# The latency budget: the largest one-way delay injected on the roundtrip link at which every promise held
# (the monitor's all_held; the logger's strict bands only where no monitor ran) in this and every smaller row.
# Launch file `demo.yaml`, link `roundtrip` (netem `delay=<d>ms` on: plant, controller), scenario `deploy/scenarios/paper.yaml`, duration 12.000000 s. Runs started 2026-12-15 14:34:34 UTC; load average 8.10 8.99 15.08 at the start, 8.67 9.41 14.00 at the end (2-core VM shared with other builds). Tables rebuilt from those runs with `--no-run` at 14:44 UTC, when the all-held criterion became the monitor's verdict.
# compensation off (the paper's law): 2 ms
# compensation on: 2 ms
monitor:
  latency_budget_s: 0.002
