# Observer process defaults (components/observer/node.h). Gains, Tc1 and mode: the scenario's observer section.
observer:
  status_period: 1.0         # s between ObserverStatus samples (also sent at every re-arm)
  source_id: observer
