# Bridge process defaults (components/bridge/node.h, docs/bridge.md).
bridge:
  address: 127.0.0.1         # listen address (--address); 0.0.0.0 serves every interface
  port: 8765                 # TCP port (--port; 0 = any free port, logged at start)
  scene_rate: 50             # Hz, at most: skyarm/bridge/tf and skyarm/bridge/scene (--scene-rate)
  series_rate: 100           # Hz, at most: skyarm/bridge/tracking (--series-rate)
  relay_rate: 100            # Hz, about: relayed per-step topics, filtered by their writers (--relay-rate; 0: every sample)
  max_client_buffer: 2097152 # bytes waiting for one client before its new messages are dropped
  poll_period: 0.002         # s between takes from the readers (their histories hold >= 1000 samples)
  source_id: bridge          # participant name and DDS Security identity
