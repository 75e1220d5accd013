#pragma once
/// @file
/// The reference process: the scenario's reference eta_d(t) and its first two derivatives
/// (sim::Signal, analytic).
///
/// I/O contract
///   reads      skyarm/plant/state           PlantState  periodic_reader | lockstep_reader
///              skyarm/sim/control           SimControl  status_reader (shutdown)
///   publishes  skyarm/reference/trajectory  Reference   reference_writer | lockstep_writer
///
/// Time base
///   lockstep: one sample per plant state k: eta_d(t_k) with header.state_seq = k, seq = k,
///     sim_time = t_k, the state's epoch (the controller waits for exactly this one).
///   realtime: one sample per plant state, published by the state reader's listener as the
///     state arrives (no timer of its own: docs/realtime.md), with eta_d at this process's
///     current time on the PLANT's time base: sim time now = wall_now - offset, where offset =
///     min over received states of (header.publish_time_ns - sim_time) (the plant publishes a
///     state right after its tick, so the minimum is the tightest estimate of the wall time of
///     t = 0; state 0, republished until the loop closes, only sets a provisional base). If the
///     plant's timer ever skips ticks after a stall (it counts them), its sim time falls behind
///     and this reference leads by the skipped time until the next reset. header.state_seq is
///     the newest state seen. So a controller holding a stale state compares it with eta_d at
///     the current time (docs/decisions.md: a controller not told about latency does exactly
///     that). Across hosts this needs synchronized wall clocks (PTP/NTP); on one host it is exact
///     up to the plant's publish jitter. Nothing is published before the first state.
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
