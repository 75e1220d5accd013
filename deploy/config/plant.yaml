# Plant process defaults (components/plant/node.h). Every key is optional; unknown keys are errors.
plant:
  duration: -1               # s of sim time; -1 = the scenario's duration; 0 = until stopped (realtime)
  status_period: 0.2         # s between PlantStatus samples (also sent on every mode change)
  publish_acceleration: true # measured eta_ddot in the state (observer mode measured_acceleration)
  min_state_readers: 1       # startup: state readers to wait for (observer and controller: 2)
  min_truth_readers: 0       # startup: truth readers to wait for (logger, monitor: 2); --min-truth-readers
  source_id: plant
  config_mismatch: refuse    # a process with another configuration (scenario, mode): refuse = exit 2 before the loop closes, a controller joining later is fenced; warn = log only
stale:                       # realtime command-stream watchdog
  hold_after: 0.05           # s without a fresh good command -> PLANT_HOLDING (last good command held)
  safe_after: 0.25           # s -> PLANT_SAFE: gravity compensation with damping (common/control/safe_action.h)
safe:
  damping: [4, 4, 4, 2, 2, 2, 0.05, 0.05]  # K_d per coordinate (N s/m, N m s/rad), >= 0
lockstep:
  command_timeout: 10        # s of wall time to wait for the command of one step before exiting 1
  republish_after: 0.25      # s without that command -> state k is sent again (a reader missed it); < command_timeout
hotswap:
  request_window: 5          # s: an owner change to the controller a SwitchRequest named within this time is timed from the request
  blend_time: 0.04           # s: at an owner change the plant moves from the last applied command to the new owner's over this time (0 = off; docs/failover.md)
