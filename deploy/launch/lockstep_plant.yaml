# Plant overrides for deploy/launch/lockstep.yaml (keys and defaults: deploy/config/plant.yaml).
# In lockstep nothing may join late: the plant publishes each state once (again only when its
# command is late, lockstep.republish_after) and waits for its command, so it waits for all
# three state readers (observer, controller, logger).
plant:
  min_state_readers: 3
