#pragma once
/// @file
/// What the bridge computes on top of the relayed topics (docs/bridge.md "Bridge channels"),
/// as JSON messages with a JSON Schema each, the encoding Foxglove reads with no plugin:
///
///   skyarm/bridge/tf        foxglove.FrameTransforms  world -> airframe, link1, link2, reference
///   skyarm/bridge/scene     foxglove.SceneUpdate      the drone, both links, the reference and
///                                                     the trails of both (entity metadata: seq,
///                                                     sim_time of the state drawn)
///   skyarm/bridge/tracking  skyarm.bridge.Tracking    per-coordinate tracking error eta - eta_d
///                                                     and the band, ||delta - delta_hat|| and
///                                                     its band, the adaptive gain
///   skyarm/bridge/alarms    foxglove.Log              the monitor's alarms as log lines
///
/// Poses come from dynamics::Model::body_poses (the model's own kinematics). eta_d for state k
/// is the reference segment in force at the state's sim time, evaluated there (exact: the
/// closed form the controllers and the monitor evaluate). ||delta - delta_hat|| pairs each estimate with the truth of the state it was
/// computed from (header.state_seq), like the monitor. No DDS here: inputs are decoded messages.

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>

#include "common/dynamics/model.h"
#include "common/sim/reference_track.h"
#include "common/sim/scenario.h"
#include "idl/skyarm.h"

namespace skyarm::components::bridge {

/// The JSON Schemas of the bridge channels (schema_name -> schema text).
std::string frame_transforms_schema();
std::string scene_update_schema();
std::string tracking_schema();
std::string log_schema();

class Views {
 public:
  /// `model`: the plant's parameters (geometry of the drawing); bands from the scenario.
  Views(const dynamics::ModelParams& model, const sim::MetricTolerances& bands);

  void on_reference(const msg::ReferenceSegment& r);
  void on_truth(const msg::PlantTruth& t);
  void on_estimate(const msg::DisturbanceEstimate& e);
  void on_controller_status(const msg::ControllerStatus& s);

  /// The four messages computed from one state. `stamp_ns`: the timestamp they carry (the
  /// bridge's receive time of the state). False if the state has the wrong size.
  struct StateViews {
    std::string transforms;  ///< foxglove.FrameTransforms
    std::string scene;       ///< foxglove.SceneUpdate
    std::string tracking;    ///< skyarm.bridge.Tracking
  };
  bool on_state(const msg::PlantState& s, std::uint64_t stamp_ns, bool want_3d, bool want_tracking,
                StateViews* out);

  /// The alarm as a foxglove.Log message.
  static std::string alarm_log(const msg::MonitorAlarm& a, std::uint64_t stamp_ns);

  std::uint64_t rejected() const { return rejected_; }
  /// True once a reference segment has been received (a state drawn before has no eta_d).
  bool has_reference() const { return !references_.empty(); }

 private:
  void push_trail(std::deque<Eigen::Vector3d>* trail, const Eigen::Vector3d& p);

  dynamics::Model model_;
  sim::MetricTolerances bands_;
  sim::ReferenceTrack references_;
  std::map<std::uint64_t, dynamics::VectorN> truth_;  // state seq -> delta, recent only
  std::optional<double> observer_error_;
  std::uint64_t observer_state_seq_ = 0;
  std::optional<double> rho_;
  std::string rho_controller_;
  std::deque<Eigen::Vector3d> airframe_trail_, reference_trail_;
  std::uint64_t rejected_ = 0;
};

}  // namespace skyarm::components::bridge
