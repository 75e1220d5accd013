# skyarm verify: the paper's claim as stated, "whatever the initial state". The paper's §5
# scenario (20 s, PT-AFTSMC) from random initial states: positions within +-50 m, angles within
# +-1 rad, every rate within +-5 (the ranges of the 20-start unit test, at scale). Nothing else
# varies. docs/verification.md explains every key.
#   build/bin/skyarm verify --config deploy/verify/paper_initial_states.yaml --out verify-out/initial
name: paper-initial-states
scenario: ../scenarios/paper.yaml
law: pt-aftsmc
runs: 1000
seed: 1
dimensions:
  eta.position: {distribution: uniform, min: -50, max: 50}
  eta.angles: {distribution: uniform, min: -1, max: 1}
  eta_dot.all: {distribution: uniform, min: -5, max: 5}
objective: settling_time
search: {restarts: 8, iterations: 16}
worst: 5
