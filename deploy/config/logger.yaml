# Logger process defaults (components/logger/node.h).
logger:
  out: out/distributed       # output directory (--out overrides)
  plots: true                # PNG plots via tools/plot/plot_run.py (--no-plots)
  csv_stride: 1              # every N-th record in the CSV (--csv-stride)
  drain_quiet: 0.3           # s without samples after SIM_SHUTDOWN before writing the outputs
  source_id: logger
  mcap: ""                   # MCAP recording of every topic ("" = none; --mcap overrides)
  mcap_compression: none     # none | zstd (chunk compression)
  flush_period: 0.5          # s: chunks closed and flushed at least this often (<= 1 s)
  poll_period: 0.005         # s between takes from the readers (their histories hold >= 1000 samples)
