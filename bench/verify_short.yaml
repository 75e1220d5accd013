# bench/verify_scaling.sh, memory check: the paper scenario cut to 0.5 s (so 10^4 runs fit in
# a few minutes on a shared machine); what is measured is how max RSS grows with N.
name: bench-short
scenario: ../deploy/scenarios/paper.yaml
duration: 0.5
runs: 100
seed: 12
dimensions:
  eta.position: {distribution: uniform, min: -50, max: 50}
  eta.angles: {distribution: uniform, min: -1, max: 1}
  eta_dot.all: {distribution: uniform, min: -5, max: 5}
worst: 3
