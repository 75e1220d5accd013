# bench/verify_scaling.sh: the paper's 20 s scenario (PT-AFTSMC) from random initial states,
# no search: every simulation is one full paper run. --runs sets N.
name: bench-paper
scenario: ../deploy/scenarios/paper.yaml
runs: 100
seed: 11
dimensions:
  eta.position: {distribution: uniform, min: -50, max: 50}
  eta.angles: {distribution: uniform, min: -1, max: 1}
  eta_dot.all: {distribution: uniform, min: -5, max: 5}
worst: 3
