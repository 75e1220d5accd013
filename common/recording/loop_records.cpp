/// @file
/// Feeding decoded samples into sim::RecordAssembler and writing the simulator's outputs:
/// see loop_records.h.
#include "common/recording/loop_records.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "common/config/scenario_loader.h"
#include "common/control/controllers.h"
#include "common/convert/convert.h"
#include "common/stats/latency_histogram.h"
#include "common/runtime/topics.h"
#include "common/sim/metrics.h"
#include "common/sim/output.h"
#include "common/sim/plots.h"
#include "common/recording/raw_topic.h"



namespace skyarm::recording {
namespace {

using dynamics::VectorN;
using Added = sim::RecordAssembler::Added;

Fed fed(Added a) {
  switch (a) {
    case Added::kUsed: return Fed::kUsed;
    case Added::kRestarted: return Fed::kRestarted;
    case Added::kOldEpoch: break;
  }
  return Fed::kOldEpoch;
}

/// The epoch check first (a new epoch restarts even if the sample is then rejected), as the
/// recorder always did.
Fed epoch_gate(sim::RecordAssembler& a, std::uint32_t epoch, std::uint32_t* before) {
  *before = a.epoch();
  const std::uint64_t restarts = a.restarts();
  if (!a.accept_epoch(epoch)) return Fed::kOldEpoch;
  return a.restarts() != restarts ? Fed::kRestarted : Fed::kUsed;
}

Fed merge(Fed gate, Added added) {
  const Fed f = fed(added);
  return gate == Fed::kRestarted && f == Fed::kUsed ? Fed::kRestarted : f;
}

template <class T>
Fed feed_bytes(sim::RecordAssembler& a, const std::string& bytes, std::string* error) {
  T m;
  if (!decode(bytes, &m)) {
    *error = "a sample of " + std::to_string(bytes.size()) + " bytes does not decode as " +
             runtime::Topic<T>::kTypeName;
    return Fed::kUndecodable;
  }
  return feed(a, m, error);
}

}  // namespace


Fed feed(sim::RecordAssembler& a, const msg::PlantState& s, std::string* error) {
  std::uint32_t before = 0;
  const Fed gate = epoch_gate(a, s.header().epoch(), &before);
  if (gate == Fed::kOldEpoch) return gate;
  convert::PlantStateData d;
  if (!convert::from_msg(s, &d, error)) {
    a.count_rejected(s.header().seq());
    return Fed::kRejected;
  }
  sim::StateSample st;
  st.t = d.t;
  st.eta = d.eta;
  st.eta_dot = d.eta_dot;
  st.u_applied = d.u_applied;
  st.saturated = s.saturated();
  st.applied_controller = s.applied_controller().to_string();
  return merge(gate, a.add_state(s.header().epoch(), s.header().seq(), st));
}

Fed feed(sim::RecordAssembler& a, const msg::PlantTruth& s, std::string* error) {
  std::uint32_t before = 0;
  const Fed gate = epoch_gate(a, s.header().epoch(), &before);
  if (gate == Fed::kOldEpoch) return gate;
  VectorN delta;
  if (!convert::from_msg(s, &delta, error)) {
    a.count_rejected(s.header().seq());
    return Fed::kRejected;
  }
  return merge(gate, a.add_truth(s.header().epoch(), s.header().seq(), delta));
}

Fed feed(sim::RecordAssembler& a, const msg::DisturbanceEstimate& s, std::string* error) {
  std::uint32_t before = 0;
  const Fed gate = epoch_gate(a, s.header().epoch(), &before);
  if (gate == Fed::kOldEpoch) return gate;
  if (s.header().state_seq() == msg::kNoInput) return Fed::kNoInput;
  convert::EstimateData d;
  if (!convert::from_msg(s, &d, error)) {
    a.count_rejected(s.header().state_seq());
    return Fed::kRejected;
  }
  return merge(gate, a.add_estimate(s.header().epoch(), s.header().state_seq(), {d.delta_hat, d.S}));
}

Fed feed(sim::RecordAssembler& a, const msg::ReferenceSegment& s, std::string* error) {
  sim::ReferenceSegment seg;
  if (!convert::from_msg(s, &seg, error)) {
    a.count_rejected();
    return Fed::kRejected;
  }
  a.add_reference(std::move(seg));  // (from_msg checked t_start)
  return Fed::kUsed;
}

Fed feed(sim::RecordAssembler& a, const msg::ControllerStatus& s, std::string* /*error*/) {
  std::uint32_t before = 0;
  const Fed gate = epoch_gate(a, s.header().epoch(), &before);
  if (gate == Fed::kOldEpoch) return gate;
  if (s.header().state_seq() == msg::kNoInput) return Fed::kNoInput;
  sim::StatusSample st;
  st.controller_id = s.controller_id().to_string();
  st.law = s.law().to_string();
  st.rho = s.rho();
  st.surface_norm = s.surface_norm();
  st.t0 = s.t0();
  st.reference_time = s.reference_time();
  return merge(gate, a.add_status(s.header().epoch(), s.header().state_seq(), st));
}

Fed feed(sim::RecordAssembler& a, const msg::ControlCommand& s, std::string* error) {
  std::uint32_t before = 0;
  const Fed gate = epoch_gate(a, s.header().epoch(), &before);
  if (gate == Fed::kOldEpoch) return gate;
  if (s.header().state_seq() == msg::kNoInput) return Fed::kNoInput;
  sim::CommandSample c;
  if (!convert::from_msg(s, &c.u, error)) {
    a.count_rejected();
    return Fed::kRejected;
  }
  c.controller_id = s.controller_id().to_string();
  return merge(gate, a.add_command(s.header().epoch(), s.header().state_seq(), c));
}

Fed feed_raw(sim::RecordAssembler& a, const std::string& topic, const std::string& bytes, std::string* error) {
  namespace t = runtime::topic;
  if (topic == t::kPlantState) return feed_bytes<msg::PlantState>(a, bytes, error);
  if (topic == t::kPlantTruth) return feed_bytes<msg::PlantTruth>(a, bytes, error);
  if (topic == t::kEstimate) return feed_bytes<msg::DisturbanceEstimate>(a, bytes, error);
  if (topic == t::kReference) return feed_bytes<msg::ReferenceSegment>(a, bytes, error);
  if (topic == t::kControllerStatus) return feed_bytes<msg::ControllerStatus>(a, bytes, error);
  if (topic == t::kCommand) return feed_bytes<msg::ControlCommand>(a, bytes, error);
  return Fed::kNotLoopTopic;
}

LoopOutputResult write_loop_outputs(const sim::RecordAssembler& assembler, const sim::Scenario& scenario,
                                    const LoopOutputOptions& o, const LogFn& log) {
  using Status = LoopOutputResult::Status;
  LoopOutputResult result;
  const bool lockstep = assembler.lockstep();
  const std::string mode = lockstep ? "lockstep" : "realtime";
  const sim::Assembly a = assembler.build();
  result.records = a.records.size();
  result.gaps = a.gaps();
  for (const auto& [what, n] : a.missing) {
    log(LogLevel::kWarn, std::to_string(n) + " step(s) without a " + what + " sample" +
                             (lockstep ? "" : " (filled with the previous step's value)"));
  }
  if (a.records.empty()) {
    log(LogLevel::kError, "nothing recorded: no plant state arrived" + o.no_state_hint);
    result.status = Status::kNoState;
    return result;
  }
  const auto law = control::parse_law(a.law);
  if (!law) {
    log(LogLevel::kError, "no controller status recorded: cannot tell which law ran");
    result.status = Status::kNoLaw;
    return result;
  }
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + o.out_dir + ": " + ec.message());
  const std::string yaml = config::emit_scenario_yaml(scenario);
  {
    std::ofstream file(o.out_dir + "/scenario.yaml");
    file << yaml;
    if (!file) throw std::runtime_error("cannot write " + o.out_dir + "/scenario.yaml");
  }
  result.csv = o.out_dir + "/" + control::to_string(*law) + ".csv";
  sim::write_csv(result.csv, a.records, o.csv_stride);
  if (!o.exact_csv.empty()) sim::write_csv(o.exact_csv, a.records, 1, sim::kExactCsvDigits);
  const sim::RunMetrics metrics = sim::compute_metrics(a.records, scenario, *law, a.t0);
  const double sim_span = a.records.back().t - a.records.front().t;
  nlohmann::json summary =
      sim::summary_json(scenario, yaml, {metrics}, {o.wall_seconds > 0 ? sim_span / o.wall_seconds : 0.0});
  stats::LatencyHistogram lead;
  for (double d : a.reference_leads) lead.add(d);
  const sim::SampleCounts& c = assembler.counts();
  nlohmann::json dist;
  dist["mode"] = mode;
  dist["records"] = a.records.size();
  dist["samples"] = {{"state", c.state},         {"truth", c.truth},     {"estimate", c.estimate},
                     {"reference", c.reference}, {"command", c.command}, {"controller_status", c.controller_status}};
  dist["missing"] = a.missing;
  dist["rejected_samples"] = assembler.rejected();
  dist["recording_restarts"] = assembler.restarts();
  dist["reference_lead_s"] = {{"p50", lead.p50()}, {"p99", lead.p99()},
                              {"max", lead.max()}, {"steps_behind_state", lead.invalid()}};
  for (const auto& [k, v] : o.distributed_extra.items()) dist[k] = v;
  summary["distributed"] = dist;
  for (const auto& [k, v] : o.summary_extra.items()) summary[k] = v;
  sim::write_json(o.out_dir + "/summary.json", summary);
  log(LogLevel::kInfo, "wrote " + std::to_string(a.records.size()) + " records to " + result.csv + " and " +
                           o.out_dir + "/summary.json");
  result.status = Status::kWritten;
  if (o.plots) {
    std::string why;
    const sim::PlotStatus ps = sim::plot_run({o.out_dir, scenario.observer.Tc1,
                                              scenario.controller.settling_bound(), o.title,
                                              {control::to_string(*law)}},
                                             &why);
    if (ps != sim::PlotStatus::kWritten) {
      log(LogLevel::kError, why + ": no plots; CSV and JSON are written");
      result.status = ps == sim::PlotStatus::kNoMatplotlib ? Status::kNoMatplotlib : Status::kPlotFailed;
    }
  }
  return result;
}

}  // namespace skyarm::recording
