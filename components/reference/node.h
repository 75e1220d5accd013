#pragma once
/// @file
/// The reference process: the scenario's reference eta_d(t), sent as a trajectory segment that
/// every consumer evaluates at the time it needs (docs/architecture.md, "The reference").
///
/// I/O contract
///   reads      skyarm/sim/control           SimControl        status_reader (shutdown)
///   publishes  skyarm/reference/trajectory  ReferenceSegment  status_writer (both modes)
///
/// The segment is the scenario's `reference` signal in closed form (sim::Signal: a constant and
/// damped cosines per coordinate), in force from t_start = 0 on: header.seq 0, epoch 0,
/// sim_time 0. It is written once, as soon as a reader has matched (a controller, the monitor
/// or a recorder), and kept by the reliable, transient-local writer, so that every reader that
/// matches later (a standby controller, a restarted monitor, `skyarm topic echo`) gets it too.
/// The plant's resets do not touch it (a segment is in sim time, and every epoch starts at 0).
/// Then the process waits for SIM_SHUTDOWN: a plan that changes would be one more segment with a
/// later t_start, and consumers already switch to it at that time (sim::ReferenceTrack).
///
/// Before this design the process published eta_d at every plant state, 1 000 samples a second
/// to every controller, the monitor and the recorder, for values any of them can compute
/// exactly from the closed form (bench/RESULTS.md, "Demo CPU").
///
/// Parameters: the scenario's `reference` signal; deploy/config/reference.yaml.

#include <memory>
#include <string>

#include "common/runtime/app.h"
#include "common/sim/scenario.h"

namespace skyarm::components {

struct ReferenceConfig {
  std::string source_id = "reference";
  static ReferenceConfig load(const std::string& path);
};

class ReferenceNode {
 public:
  ReferenceNode(const ReferenceConfig& config, const sim::Scenario& scenario,
                const runtime::CommonOptions& common);
  ~ReferenceNode();
  int run();
  std::string summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace skyarm::components
