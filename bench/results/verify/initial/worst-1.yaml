# skyarm verify 'paper-initial-states', worst run 1: search restart 1, score inf (settling_time)
# replay: skyarm sim --scenario worst-1.yaml --law pt-aftsmc --no-plots --out replay-1
scenario: paper-worst-1
duration: 20
control_period: 0.001
model:
  gravity: 9.81
  airframe_mass: 2
  airframe_inertia: [1.24, 1.24, 2.48]
  link_mass: [0.5, 0.5]
  link_length: [0.15, 0.15]
  link_inertia:
    - [0, 0.001, 0.001]
    - [0, 0.001, 0.001]
model_error:
  mass_scale: 1
  inertia_scale: 1
  external_force:
    - 0  # x
    - 0  # y
    - 0  # z
    - 0  # phi
    - 0  # theta
    - 0  # psi
    - 0  # q1
    - 0  # q2
plant:
  substeps: 4
  actuator_limit: none
disturbance:
  - {constant: 0, terms: [{amplitude: 0.8, omega: 0.3, phase: 0, decay: 0}]}  # x
  - {constant: 0, terms: [{amplitude: 0.8, omega: 0.25, phase: 0, decay: 0.25}]}  # y
  - {constant: 0, terms: [{amplitude: 1.2, omega: 0.5, phase: 0, decay: 0.25}]}  # z
  - {constant: 0, terms: [{amplitude: 1.1, omega: 1, phase: 0, decay: 0.25}]}  # phi
  - {constant: 0, terms: [{amplitude: 0.2, omega: 0.5, phase: 0, decay: 0.25}, {amplitude: 0.2, omega: 1, phase: 0, decay: 0.25}]}  # theta
  - {constant: 0, terms: [{amplitude: 0.6, omega: 1, phase: 0, decay: 0.15}]}  # psi
  - {constant: 0, terms: [{amplitude: 0.5, omega: 1, phase: 0, decay: 0.1}]}  # q1
  - {constant: 0, terms: [{amplitude: 0.5, omega: 1, phase: 0, decay: 0.1}]}  # q2
reference:
  - {constant: 0, terms: [{amplitude: 20, omega: 1, phase: 0, decay: 0}]}  # x
  - {constant: 0, terms: [{amplitude: 20, omega: 1, phase: -1.5707963267948966, decay: 0}]}  # y
  - 25  # z
  - 1.0471975511965976  # phi
  - 0.5235987755982988  # theta
  - 0.2617993877991494  # psi
  - 1.5707963267948966  # q1
  - 1.0471975511965976  # q2
initial_state:
  eta: [-50, 50, 15.326542464538264, -0.01865282338608143, 1, -1, 0.9850276417669019, 0.7709699418362921]
  eta_dot: [-5, -5, 5, 5, 5, 5, 5, 5]
  delta_hat: [0, 0, 0, 0, 0, 0, 0, 0]
observer:
  Tc1: 8
  p1: 2
  q1: 3
  mu: 1
  sigma: 2
  k: 0.4
  phi: 0.1
  mode: measured_acceleration
controller:
  lambda1: 10
  lambda2: 8
  m: 5
  n: 3
  p: 1
  q: 3
  c1: 1
  c2: 0.2
  c3: 0.2
  Tc2: 8
  Tc3: 2
  m2: 2
  n2: 3
  p2: 2
  q2: 3
  nu: 0.4
  phi: 0.1
  eps_s: 0.001
  compensation: estimate_plus_residual
  adaptive:
    rho0: 1
    rho_a: 0.5
    rho_b: 5
    d: 1
    k1: 2
    k2: 4
    epsilon: 2.5
metrics:
  tracking_band: 0.01
  observer_band: 0.01
