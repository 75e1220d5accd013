# Logger process defaults (components/logger/node.h).
logger:
  out: out/distributed       # output directory (--out overrides)
  plots: true                # PNG plots via tools/plot/plot_run.py (--no-plots)
  csv_stride: 1              # every N-th record in the CSV (--csv-stride)
  drain_quiet: 0.3           # s without samples after SIM_SHUTDOWN before writing the outputs
  source_id: logger
