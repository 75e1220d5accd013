# The paper's §5 simulation scenario (Zhao, Qian, Zhang, Electronics 2024, 13, 2746), every
# value spelled out. Symbols follow the paper; "(reading)" marks how SkyArm reads
# the paper where its text is garbled (docs/algorithm.md §9 lists the readings and choices).
# This file loads to exactly sim::paper_scenario() (tests/unit/sim checks it).
#
# Signals (disturbance, reference, model_error.external_force): a sequence of 8 coordinates
# [x, y, z, phi, theta, psi, q1, q2]; each is a number (a constant) or
#   {constant: c, terms: [{amplitude: a, omega: w, phase: ph, decay: l}, ...]}
# meaning c + sum a cos(w t + ph) exp(-l t).

scenario: paper
duration: 20.0          # s, the span of the paper's Figures 2-5
control_period: 0.001   # h, s (docs/algorithm.md §6: 1 kHz)

model:                  # nominal model M0, C0, G0: paper Table 1
  gravity: 9.81                        # g, m/s^2 along -z (z up)
  airframe_mass: 2.0                   # m_b, kg
  airframe_inertia: [1.24, 1.24, 2.48] # Ixx, Iyy, Izz, kg m^2
  link_mass: [0.5, 0.5]                # m1, m2, kg
  link_length: [0.15, 0.15]            # l1, l2, m
  # (reading) Table 1's "Ix = Iy = 0.001, Iz = 0": the zero belongs to the long axis, so per
  # link (x along the link, y the joint axis, z) = (0, 0.001, 0.001) kg m^2.
  link_inertia: [[0.0, 0.001, 0.001], [0.0, 0.001, 0.001]]

model_error:            # paper mode: the true plant is the nominal model
  mass_scale: 1.0
  inertia_scale: 1.0
  external_force: [0, 0, 0, 0, 0, 0, 0, 0]   # f(t), generalized force

plant:
  substeps: 4           # RK4 steps per control period (zero-order hold on u)
  actuator_limit: none  # the paper has no actuator limits

# delta(t), acceleration units, injected on the plant (paper §5).
# (reading) the text lists seven components for eight coordinates; the eighth repeats the 7th.
disturbance:
  - {constant: 0.0, terms: [{amplitude: 0.8, omega: 0.3, phase: 0.0, decay: 0.0}]}    # x: 0.8 cos(0.3t)
  - {constant: 0.0, terms: [{amplitude: 0.8, omega: 0.25, phase: 0.0, decay: 0.25}]}  # y: 0.8 cos(0.25t) e^-0.25t
  - {constant: 0.0, terms: [{amplitude: 1.2, omega: 0.5, phase: 0.0, decay: 0.25}]}   # z: 1.2 cos(0.5t) e^-0.25t
  - {constant: 0.0, terms: [{amplitude: 1.1, omega: 1.0, phase: 0.0, decay: 0.25}]}   # phi: 1.1 cos(t) e^-0.25t
  - {constant: 0.0, terms: [{amplitude: 0.2, omega: 0.5, phase: 0.0, decay: 0.25},    # theta: 0.2 (cos(0.5t)
                            {amplitude: 0.2, omega: 1.0, phase: 0.0, decay: 0.25}]}   #   + cos(t)) e^-0.25t
  - {constant: 0.0, terms: [{amplitude: 0.6, omega: 1.0, phase: 0.0, decay: 0.15}]}   # psi: 0.6 cos(t) e^-0.15t
  - {constant: 0.0, terms: [{amplitude: 0.5, omega: 1.0, phase: 0.0, decay: 0.1}]}    # q1: 0.5 cos(t) e^-0.1t
  - {constant: 0.0, terms: [{amplitude: 0.5, omega: 1.0, phase: 0.0, decay: 0.1}]}    # q2: (reading) = q1's

# eta_d(t) = [20 cos t, 20 sin t, 25, pi/3, pi/6, pi/12, pi/2, pi/3] (paper §5);
# 20 sin t is written 20 cos(t - pi/2). Angles in rad, printed to round-trip exactly.
reference:
  - {constant: 0.0, terms: [{amplitude: 20.0, omega: 1.0, phase: 0.0, decay: 0.0}]}                  # x_d = 20 cos t
  - {constant: 0.0, terms: [{amplitude: 20.0, omega: 1.0, phase: -1.5707963267948966, decay: 0.0}]}  # y_d = 20 sin t
  - 25.0                 # z_d, m
  - 1.0471975511965976   # phi_d = pi/3
  - 0.5235987755982988   # theta_d = pi/6
  - 0.2617993877991494   # psi_d = pi/12
  - 1.5707963267948966   # q1_d = pi/2
  - 1.0471975511965976   # q2_d = pi/3

# (reading) eta(0) = 0, eta_dot(0) = 0; delta_hat(0) = 0 and xi(0) = eta_dot(0).
initial_state:
  eta: [0, 0, 0, 0, 0, 0, 0, 0]
  eta_dot: [0, 0, 0, 0, 0, 0, 0, 0]
  delta_hat: [0, 0, 0, 0, 0, 0, 0, 0]

observer:               # predefined-time NDO, Theorem 1
  Tc1: 8.0              # predefined time, s
  p1: 2.0               # l = p1/q1 = 2/3
  q1: 3.0
  mu: 1.0
  sigma: 2.0            # must bound ||d delta/dt|| (here <= 1.69 by the analytic bound)
  k: 0.4
  phi: 0.1              # (reading) Sat boundary layer, not given in the paper
  mode: measured_acceleration   # (a) the plant reports eta_ddot; or: differentiation (b)

controller:
  # FTSMC (eq. 58) / AFTSMC (Theorem 2): S2 = w_dot + lambda1 w + lambda2 sig^(m/n)(w)
  lambda1: 10.0
  lambda2: 8.0
  m: 5.0                # r1 = m/n = 5/3
  n: 3.0
  p: 1.0                # r0 = p/q = 1/3
  q: 3.0
  c1: 1.0               # FTSMC switching gain
  c2: 0.2
  c3: 0.2
  # PT-AFTSMC (Theorem 3)
  Tc2: 8.0              # reaching time bound, s
  Tc3: 2.0              # sliding time bound, s
  m2: 2.0               # r = m2/n2 = 2/3
  n2: 3.0
  p2: 2.0               # chi = p2/q2 = 2/3
  q2: 3.0
  nu: 0.4               # (reading) the text's "mu = 0.4" in the controller list is nu
  phi: 0.1              # (reading) Sat boundary layer, shared with the observer
  eps_s: 0.001          # nonsingular continuation radius of sig^(1-r) (docs/algorithm.md §4)
  # (paper) delta_c = delta_hat + S, the paper's u1; or: estimate (delta_c = delta_hat)
  compensation: estimate_plus_residual
  adaptive:             # rho(t), shared by AFTSMC and PT-AFTSMC
    rho0: 1.0           # rho(0)
    rho_a: 0.5
    rho_b: 5.0
    d: 1.0
    k1: 2.0             # (reading) D1 = d (1 + k1 exp(-||S||))
    k2: 4.0             # (reading) D2 = d (1 + k2 exp(-||S||))
    epsilon: 2.5

metrics:                # docs/algorithm.md §7
  tracking_band: 0.01   # on |w_i|, m or rad
  observer_band: 0.01   # on ||S|| and ||delta - delta_hat||
