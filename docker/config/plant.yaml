# Plant in the compose deployment (docker/docker-compose.yml): start the timer only once the
# observer, the reference, both controllers and the logger read the state (5 readers). The
# monitor (compose profile "monitor") is not waited for. Every other key: the defaults of
# components/plant/node.h.
plant:
  min_state_readers: 5
