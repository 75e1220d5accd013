# Monitor config fragment written by `skyarm sweep` (tools/skyarm/sweep.h).
# The latency budget: the largest one-way delay injected on the roundtrip link at which every promise held
# (logger: observer by Tc1, PT-AFTSMC by Tc2 + Tc3; monitor: all_held) in this and every smaller row.
# Launch file `demo.yaml`, link `roundtrip` (netem `delay=<d>ms` on: plant, controller), scenario `/work/main/deploy/scenarios/paper.yaml`, duration of the scenario. Started 2026-12-15 14:11:03 UTC; load average 24.37 23.86 21.58 at the start, 18.01 22.02 22.30 at the end (2-core VM shared with other builds).
# compensation off (the paper's law): none (the promise broke at the smallest delay)
# compensation on: none (the promise broke at the smallest delay)
# No positive budget: the monitor keeps its configured latency_budget_s.
