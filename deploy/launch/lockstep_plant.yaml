# Plant overrides for deploy/launch/lockstep.yaml (keys and defaults: deploy/config/plant.yaml).
# In lockstep nothing may join late: the plant publishes state 0 once and waits for its
# command, so it waits for all four state readers (observer, reference, controller, logger).
plant:
  min_state_readers: 4
