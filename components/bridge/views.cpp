#include "components/bridge/views.h"

#include <cmath>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "common/convert/convert.h"
#include "common/dynamics/kinematics.h"

namespace skyarm::components::bridge {

namespace {

using json = nlohmann::json;
using dynamics::kDof;
using dynamics::VectorN;

constexpr std::size_t kTruthHistory = 2000;
constexpr std::size_t kTrailPoints = 400;        // one per drawn state (8 s at 50 Hz)

json stamp(std::uint64_t ns) {
  return {{"sec", ns / 1000000000ull}, {"nsec", ns % 1000000000ull}};
}
json vec3(const Eigen::Vector3d& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
json quat(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}
json color(double r, double g, double b, double a) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }
json pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& r) { return {{"position", vec3(p)}, {"orientation", quat(r)}}; }
json identity_pose() { return pose(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()); }

json transform(std::uint64_t ns, const std::string& child, const Eigen::Vector3d& p, const Eigen::Matrix3d& r) {
  return {{"timestamp", stamp(ns)}, {"parent_frame_id", "world"}, {"child_frame_id", child},
          {"translation", vec3(p)}, {"rotation", quat(r)}};
}

json cube(const Eigen::Vector3d& at, const Eigen::Vector3d& size, const json& c) {
  return {{"pose", pose(at, Eigen::Matrix3d::Identity())}, {"size", vec3(size)}, {"color", c}};
}

/// An entity with every primitive list present (Foxglove reads absent lists as empty, other
/// viewers may not).
json entity(std::uint64_t ns, const std::string& frame, const std::string& id, const json& metadata) {
  return {{"timestamp", stamp(ns)}, {"frame_id", frame}, {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}}, {"frame_locked", true}, {"metadata", metadata},
          {"arrows", json::array()}, {"cubes", json::array()}, {"spheres", json::array()},
          {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
          {"texts", json::array()}, {"models", json::array()}};
}

json line_strip(const std::deque<Eigen::Vector3d>& points, const json& c) {
  json pts = json::array();
  for (const auto& p : points) pts.push_back(vec3(p));
  return {{"type", 0}, {"pose", identity_pose()}, {"thickness", 0.03}, {"scale_invariant", false},
          {"points", pts}, {"color", c}, {"colors", json::array()}, {"indices", json::array()}};
}

bool read_vector(const std::vector<double>& in, VectorN* out) {
  std::string error;
  return convert::from_msg(in, "", out, &error);
}

// JSON Schemas: the fields the bridge writes (Foxglove identifies the 3D types by schema name).
const char* kTimeSchema = R"({"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0}}})";
const char* kVec3Schema = R"({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}})";
const char* kQuatSchema = R"({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}})";
const char* kColorSchema = R"({"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}}})";

json schema(const char* text) { return json::parse(text); }
json pose_schema() {
  return {{"type", "object"}, {"properties", {{"position", schema(kVec3Schema)}, {"orientation", schema(kQuatSchema)}}}};
}
json array_of(const json& item) { return {{"type", "array"}, {"items", item}}; }

}  // namespace

std::string frame_transforms_schema() {
  const json tf = {{"type", "object"},
                   {"properties",
                    {{"timestamp", schema(kTimeSchema)},
                     {"parent_frame_id", {{"type", "string"}}},
                     {"child_frame_id", {{"type", "string"}}},
                     {"translation", schema(kVec3Schema)},
                     {"rotation", schema(kQuatSchema)}}}};
  return json({{"title", "foxglove.FrameTransforms"},
               {"type", "object"},
               {"properties", {{"transforms", array_of(tf)}}}})
      .dump();
}

std::string scene_update_schema() {
  const json sized = {{"type", "object"},
                      {"properties", {{"pose", pose_schema()}, {"size", schema(kVec3Schema)}, {"color", schema(kColorSchema)}}}};
  const json cylinder = {{"type", "object"},
                         {"properties",
                          {{"pose", pose_schema()}, {"size", schema(kVec3Schema)}, {"bottom_scale", {{"type", "number"}}},
                           {"top_scale", {{"type", "number"}}}, {"color", schema(kColorSchema)}}}};
  const json line = {{"type", "object"},
                     {"properties",
                      {{"type", {{"type", "integer"}}}, {"pose", pose_schema()}, {"thickness", {{"type", "number"}}},
                       {"scale_invariant", {{"type", "boolean"}}}, {"points", array_of(schema(kVec3Schema))},
                       {"color", schema(kColorSchema)}, {"colors", array_of(schema(kColorSchema))},
                       {"indices", array_of({{"type", "integer"}})}}}};
  const json kv = {{"type", "object"}, {"properties", {{"key", {{"type", "string"}}}, {"value", {{"type", "string"}}}}}};
  const json any_list = array_of({{"type", "object"}});
  const json ent = {{"type", "object"},
                    {"properties",
                     {{"timestamp", schema(kTimeSchema)}, {"frame_id", {{"type", "string"}}}, {"id", {{"type", "string"}}},
                      {"lifetime", schema(kTimeSchema)}, {"frame_locked", {{"type", "boolean"}}},
                      {"metadata", array_of(kv)}, {"arrows", any_list}, {"cubes", array_of(sized)},
                      {"spheres", array_of(sized)}, {"cylinders", array_of(cylinder)}, {"lines", array_of(line)},
                      {"triangles", any_list}, {"texts", any_list}, {"models", any_list}}}};
  const json deletion = {{"type", "object"},
                         {"properties", {{"timestamp", schema(kTimeSchema)}, {"type", {{"type", "integer"}}}, {"id", {{"type", "string"}}}}}};
  return json({{"title", "foxglove.SceneUpdate"},
               {"type", "object"},
               {"properties", {{"deletions", array_of(deletion)}, {"entities", array_of(ent)}}}})
      .dump();
}

std::string tracking_schema() {
  json coords = {{"type", "object"}, {"properties", json::object()}};
  for (int i = 0; i < kDof; ++i) coords["properties"][dynamics::kCoordinateNames[i]] = {{"type", "number"}};
  const json num = {{"type", "number"}};
  return json({{"title", "skyarm.bridge.Tracking"},
               {"type", "object"},
               {"properties",
                {{"seq", {{"type", "integer"}}},
                 {"epoch", {{"type", "integer"}}},
                 {"sim_time", num},
                 {"error", coords},
                 {"max_abs_error", num},
                 {"band", num},
                 {"neg_band", num},
                 {"observer_error", num},
                 {"observer_band", num},
                 {"observer_state_seq", {{"type", "integer"}}},
                 {"rho", num},
                 {"rho_controller", {{"type", "string"}}}}}})
      .dump();
}

std::string log_schema() {
  return json({{"title", "foxglove.Log"},
               {"type", "object"},
               {"properties",
                {{"timestamp", schema(kTimeSchema)},
                 {"level", {{"type", "integer"}, {"minimum", 0}, {"maximum", 5}}},
                 {"message", {{"type", "string"}}},
                 {"name", {{"type", "string"}}},
                 {"file", {{"type", "string"}}},
                 {"line", {{"type", "integer"}}}}}})
      .dump();
}

Views::Views(const dynamics::ModelParams& model, const sim::MetricTolerances& bands) : model_(model), bands_(bands) {}

void Views::on_reference(const msg::ReferenceSegment& r) {
  sim::ReferenceSegment s;
  std::string error;
  if (!convert::from_msg(r, &s, &error)) {
    ++rejected_;
    return;
  }
  references_.add(std::move(s));
}

void Views::on_truth(const msg::PlantTruth& t) {
  VectorN d;
  if (!read_vector(t.delta(), &d)) {
    ++rejected_;
    return;
  }
  truth_[t.header().seq()] = d;
  while (truth_.size() > kTruthHistory) truth_.erase(truth_.begin());
}

void Views::on_estimate(const msg::DisturbanceEstimate& e) {
  VectorN d_hat;
  if (!read_vector(e.delta_hat(), &d_hat)) {
    ++rejected_;
    return;
  }
  auto it = truth_.find(e.header().state_seq());
  if (it == truth_.end()) return;  // its truth not (yet) seen: no pair
  observer_error_ = (it->second - d_hat).norm();
  observer_state_seq_ = it->first;
}

void Views::on_controller_status(const msg::ControllerStatus& s) {
  if (!s.active() || !std::isfinite(s.rho())) return;  // the adaptive gain of the owner
  rho_ = s.rho();
  rho_controller_ = s.controller_id().to_string();
}

void Views::push_trail(std::deque<Eigen::Vector3d>* trail, const Eigen::Vector3d& p) {
  trail->push_back(p);
  if (trail->size() > kTrailPoints) trail->pop_front();
}

bool Views::on_state(const msg::PlantState& s, std::uint64_t stamp_ns, bool want_3d, bool want_tracking,
                     StateViews* out) {
  VectorN eta;
  if (!read_vector(s.eta(), &eta)) {
    ++rejected_;
    return false;
  }
  out->transforms.clear();
  out->scene.clear();
  out->tracking.clear();
  const std::uint64_t seq = s.header().seq();
  const double t = s.header().sim_time();
  const sim::ReferenceSegment* segment = references_.at(t);
  std::optional<VectorN> eta_d;
  if (segment) eta_d = segment->signal.value(t);

  if (want_3d) {
    const auto poses = dynamics::body_poses(model_.params(), eta);
    const auto& p = model_.params();
    json tfs = json::array();
    tfs.push_back(transform(stamp_ns, "airframe", poses[0].position, poses[0].rotation));
    for (int j = 0; j < dynamics::kNumJoints; ++j) {
      tfs.push_back(transform(stamp_ns, "link" + std::to_string(j + 1), poses[1 + j].position, poses[1 + j].rotation));
    }
    // The reference pose: eta_d's position and attitude (ZYX Euler, like the airframe).
    if (eta_d) {
      VectorN eta_ref = eta;
      eta_ref.head<6>() = eta_d->head<6>();
      const auto ref_poses = dynamics::body_poses(model_.params(), eta_ref);
      tfs.push_back(transform(stamp_ns, "reference", ref_poses[0].position, ref_poses[0].rotation));
    }
    out->transforms = json({{"transforms", tfs}}).dump();

    json meta = json::array({{{"key", "seq"}, {"value", std::to_string(seq)}},
                             {{"key", "sim_time"}, {"value", json(t).dump()}}});
    json entities = json::array();
    json body = entity(stamp_ns, "airframe", "airframe", meta);
    body["cubes"].push_back(cube(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.5, 0.5, 0.08), color(0.2, 0.4, 0.9, 1.0)));
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        body["cylinders"].push_back({{"pose", pose(Eigen::Vector3d(0.3 * sx, 0.3 * sy, 0.06), Eigen::Matrix3d::Identity())},
                                     {"size", vec3(Eigen::Vector3d(0.3, 0.3, 0.02))},
                                     {"bottom_scale", 1.0},
                                     {"top_scale", 1.0},
                                     {"color", color(0.6, 0.6, 0.6, 0.8)}});
      }
    }
    entities.push_back(body);
    for (int j = 0; j < dynamics::kNumJoints; ++j) {
      json link = entity(stamp_ns, "link" + std::to_string(j + 1), "link" + std::to_string(j + 1), meta);
      link["cubes"].push_back(cube(Eigen::Vector3d::Zero(), Eigen::Vector3d(p.link_length[j], 0.03, 0.03),
                                   j == 0 ? color(1.0, 0.5, 0.0, 1.0) : color(1.0, 0.8, 0.0, 1.0)));
      entities.push_back(link);
    }
    push_trail(&airframe_trail_, poses[0].position);
    if (eta_d) {
      json target = entity(stamp_ns, "reference", "reference", meta);
      target["spheres"].push_back(cube(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.15, 0.15, 0.15), color(0.1, 0.9, 0.2, 0.8)));
      entities.push_back(target);
      push_trail(&reference_trail_, eta_d->head<3>());
    }
    json trails = entity(stamp_ns, "world", "trails", meta);
    trails["frame_locked"] = false;
    trails["lines"].push_back(line_strip(airframe_trail_, color(0.2, 0.4, 0.9, 0.7)));
    trails["lines"].push_back(line_strip(reference_trail_, color(0.1, 0.9, 0.2, 0.7)));
    entities.push_back(trails);
    out->scene = json({{"deletions", json::array()}, {"entities", entities}}).dump();
  }

  if (want_tracking) {
    json m = {{"seq", seq}, {"epoch", s.header().epoch()}, {"sim_time", t}, {"band", bands_.tracking_band},
              {"neg_band", -bands_.tracking_band}, {"observer_band", bands_.observer_band}};
    if (eta_d) {
      json err = json::object();
      double worst = 0.0;
      for (int i = 0; i < kDof; ++i) {
        const double w = eta(i) - (*eta_d)(i);
        err[dynamics::kCoordinateNames[i]] = w;
        worst = std::max(worst, std::abs(w));
      }
      m["error"] = err;
      m["max_abs_error"] = worst;
    }
    if (observer_error_) {
      m["observer_error"] = *observer_error_;
      m["observer_state_seq"] = observer_state_seq_;
    }
    if (rho_) {
      m["rho"] = *rho_;
      m["rho_controller"] = rho_controller_;
    }
    out->tracking = m.dump();
  }
  return true;
}

std::string Views::alarm_log(const msg::MonitorAlarm& a, std::uint64_t stamp_ns) {
  static const char* kKinds[] = {"deadline_miss", "start_timeout", "promise_broken", "cleared"};
  static const char* kCauses[] = {"none", "latency", "disturbance_rate", "saturation", "not_started", "other"};
  const int kind = static_cast<int>(a.kind());
  const int cause = static_cast<int>(a.cause());
  const char* kind_s = kind >= 0 && kind < 4 ? kKinds[kind] : "unknown";
  const char* cause_s = cause >= 0 && cause < 6 ? kCauses[cause] : "unknown";
  int level = 3;  // WARNING
  if (a.kind() == msg::ALARM_PROMISE_BROKEN) level = 4;  // ERROR
  if (a.kind() == msg::ALARM_CLEARED) level = 2;         // INFO
  const std::string text = std::string(kind_s) + " " + a.subject().to_string() + " (cause " + cause_s + ", value " +
                           std::to_string(a.value()) + ", bound " + std::to_string(a.bound()) + ", t " +
                           std::to_string(a.t_check()) + " s, alarm " + std::to_string(a.alarm_id()) + "): " + a.detail().to_string();
  return json({{"timestamp", stamp(stamp_ns)}, {"level", level}, {"message", text},
               {"name", a.header().source_id().to_string()}, {"file", ""}, {"line", 0}})
      .dump();
}

}  // namespace skyarm::components::bridge
