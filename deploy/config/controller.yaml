# Controller process defaults (components/controller/node.h). Gains, Tc2, Tc3: the scenario's controller section.
controller:
  law: pt-aftsmc             # ftsmc | aftsmc | pt-aftsmc (--law overrides)
  id: ""                     # "" = controller/<law> (--id overrides)
  strength: 10               # OWNERSHIP_STRENGTH of the command writer (--strength overrides)
  shadow: true               # a standby runs its law and writes at its lower strength (false / --no-shadow: it starts the law on takeover)
realtime:
  estimate_wait: 0.0005      # s to wait for the estimate computed from a new state before using the newest one
  max_input_age: 0.02        # s: a state older than this when used is not acted on (the process stalled)
  peer_timeout: 0.1          # s: a stronger controller silent this long no longer makes this one standby
  stall_after: 0.05          # s: the loop not running this long past its requested wait is a stall (SIGSTOP, starvation)
  stall_recovery: 0.1        # s of silence after this process noticed its own stall (SIGSTOP); a stalled owner also steps below the controller that took over
  takeover_confirm: 0.02     # s: a standby of another law takes over only after the command the plant applies is this old (owner silent; < peer_timeout; docs/failover.md)
compensation:                # latency compensation (components/controller/compensation.h); off = the paper's law
  enabled: false             # predict the state to the time the command acts (nominal model, delta_hat, commands in flight)
  substeps: 1                # RK4 steps per control period in the prediction
  max_horizon: 250           # periods: cap on the horizon n = round(median applied_command_age / h) - 1
  age_window: 25             # samples of the plant's applied_command_age in the median
