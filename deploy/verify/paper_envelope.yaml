# skyarm verify: where the paper's promises stop holding. The paper's §5 scenario (PT-AFTSMC,
# its own initial state) with what the theorems assume varied over declared ranges:
#   - disturbance: amplitudes x [0.5, 2] and rates x [0.5, 2] (||d delta/dt|| up to 4 x 1.69,
#     above the observer's sigma = 2 for the upper part: Theorem 1's assumption fails there);
#   - state and command delay: 0..10 ms each (whole 1 ms periods; no compensation);
#   - actuator limit: [0.25, 4] x actuator_limit_base (a limit the paper does not have).
# The report bins the residual after Tc2 + Tc3 by each dimension (the envelope plots). Model
# error (model.mass_scale, model.inertia_scale) is left out: it breaks the observer's sigma
# assumption at once (README, model_error.yaml) and would hide the rest; add it to see that.
#   build/bin/skyarm verify --config deploy/verify/paper_envelope.yaml --out verify-out/envelope
name: paper-envelope
scenario: ../scenarios/paper.yaml
duration: 14          # the promise is checked on [Tc2 + Tc3, 14 s] = [10 s, 14 s]
law: pt-aftsmc
runs: 1000
seed: 2
dimensions:
  disturbance.amplitude_scale: {distribution: uniform, min: 0.5, max: 2}
  disturbance.rate_scale: {distribution: uniform, min: 0.5, max: 2}
  delay.state: {distribution: uniform, min: 0, max: 0.010}
  delay.command: {distribution: uniform, min: 0, max: 0.010}
  actuator.limit_scale: {distribution: uniform, min: 0.25, max: 4}
# Per-coordinate limit at scale 1 (N for x y z, N m for the angles and joints). After the first
# 3 s the paper's run needs up to 62, 60, 30 N and 2.8, 1.5, 2.6, 3.0, 0.8 N m (its start asks
# for thousands: the limit clips the reaching phase); so scale 0.25 starves the steady state.
actuator_limit_base: [100, 100, 100, 10, 10, 10, 5, 5]
compensation: false
objective: residual
search: {restarts: 8, iterations: 16}
worst: 5
