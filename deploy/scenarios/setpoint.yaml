# Constant set-point hover: the paper's model, disturbance and gains (omitted sections take the
# paper's defaults), but a fixed target instead of the circle. Starting on the ground at rest,
# the manipulator climbs to 10 m, holds a level attitude with a 30 deg yaw and points the arm
# down (q1 = pi/2) with the forearm straight (q2 = 0). A set-point is the zero-term signal.
scenario: setpoint
duration: 20.0
control_period: 0.001
reference: [2.0, -1.0, 10.0, 0.0, 0.0, 0.5235987755982988, 1.5707963267948966, 0.0]
initial_state:
  eta: [0, 0, 0, 0, 0, 0, 0, 0]
  eta_dot: [0, 0, 0, 0, 0, 0, 0, 0]
  delta_hat: [0, 0, 0, 0, 0, 0, 0, 0]
