# Reference process defaults (components/reference/node.h). The signal: the scenario's reference section.
reference:
  source_id: reference
