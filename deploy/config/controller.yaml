# Controller process defaults (components/controller/node.h). Gains, Tc2, Tc3: the scenario's controller section.
controller:
  law: pt-aftsmc             # ftsmc | aftsmc | pt-aftsmc (--law overrides)
  id: ""                     # "" = controller/<law> (--id overrides)
  strength: 10               # OWNERSHIP_STRENGTH of the command writer (--strength overrides)
realtime:
  estimate_wait: 0.0005      # s to wait for the estimate computed from a new state before using the newest one
  max_input_age: 0.02        # s: a state older than this when used is not acted on (the process stalled)
  peer_timeout: 0.1          # s: a stronger controller silent this long no longer makes this one standby
