# Model-error mode (docs/algorithm.md §1): the true plant is 20 % heavier with 30 % more inertia than
# the nominal model the observer and controllers use, and an external force f(t) acts on it (a
# gusty wind on x/y, a payload bump on z, a yaw torque). The total disturbance the observer
# sees is then the paper's eq. (24): delta_inj plus the model mismatch plus M^-1 f.
# With the paper's observer gains the measured ||d delta/dt|| here is about 5-7 after 8 s (and
# far larger in the first second, where u jumps), above sigma = 2: Theorem 1's assumption fails
# and `skyarm sim` reports the observer guarantee VIOLATED (||delta - delta_hat|| ~ 1.4 after
# Tc1) while PT-AFTSMC still tracks (delta_hat + S is the raw disturbance measurement). Adding
#   observer: {sigma: 8}
# restores the assumption and the guarantee holds (worst 6.9e-3 against the 1e-2 band); much
# larger sigma does not help, because the discrete switching term chatters by about h * sigma.
# Keep inertia_scale > 0.5 with compensation estimate_plus_residual: docs/algorithm.md §4 shows that
# loop is unstable when the true inertia is below half the nominal one.
scenario: model_error
duration: 20.0
control_period: 0.001
model_error:
  mass_scale: 1.2
  inertia_scale: 1.3
  external_force:
    - {constant: 0.5, terms: [{amplitude: 1.0, omega: 0.7, phase: 0.0, decay: 0.0}]}   # x, N
    - {constant: 0.0, terms: [{amplitude: 0.8, omega: 0.4, phase: 1.0, decay: 0.1}]}   # y, N
    - {constant: -1.0, terms: [{amplitude: 1.5, omega: 0.2, phase: 0.0, decay: 0.2}]}  # z, N
    - 0.0                                                                              # phi, N m
    - 0.0                                                                              # theta, N m
    - {constant: 0.05, terms: [{amplitude: 0.1, omega: 1.0, phase: 0.0, decay: 0.0}]}  # psi, N m
    - 0.0                                                                              # q1, N m
    - 0.0                                                                              # q2, N m
