/// @file
/// Text form of SkyArm messages (format in message_text.h).

#include "tools/skyarm/message_text.h"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "common/config/effective_config.h"

namespace skyarm::tools {
namespace {

std::string number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string list(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ", ";
    out += number(v[i]);
  }
  return out + "]";
}

/// YAML double-quoted string (escapes quotes, backslashes and control characters).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

std::string input_seq(unsigned long long seq) {
  return seq == msg::kNoInput ? "null" : std::to_string(seq);
}

class Text {
 public:
  Text& header(const msg::SampleHeader& h) {
    out_ << "header:\n"
         << "  seq: " << h.seq() << "\n"
         << "  epoch: " << h.epoch() << "\n"
         << "  sim_time: " << number(h.sim_time()) << "\n"
         << "  publish_time_ns: " << h.publish_time_ns() << "  # "
         << format_utc_ns(h.publish_time_ns()) << "\n"
         << "  source_id: " << quoted(h.source_id().to_string()) << "\n"
         << "  inputs: {state_seq: " << input_seq(h.state_seq())
         << ", reference_seq: " << input_seq(h.reference_seq())
         << ", estimate_seq: " << input_seq(h.estimate_seq())
         << ", command_seq: " << input_seq(h.command_seq()) << "}\n";
    return *this;
  }
  Text& vec(const char* key, const std::vector<double>& v) {
    out_ << key << ": " << list(v) << "\n";
    return *this;
  }
  Text& num(const char* key, double v) {
    out_ << key << ": " << number(v) << "\n";
    return *this;
  }
  Text& uint(const char* key, unsigned long long v) {
    out_ << key << ": " << v << "\n";
    return *this;
  }
  Text& seq(const char* key, unsigned long long v) {
    out_ << key << ": " << input_seq(v) << "\n";
    return *this;
  }
  Text& str(const char* key, const std::string& v) {
    out_ << key << ": " << quoted(v) << "\n";
    return *this;
  }
  Text& flag(const char* key, bool v) {
    out_ << key << ": " << (v ? "true" : "false") << "\n";
    return *this;
  }
  Text& raw(const char* key, const std::string& v) {
    out_ << key << ": " << v << "\n";
    return *this;
  }
  /// A block list, one flow map per item ("key: []" when empty).
  Text& items(const char* key, const std::vector<std::string>& maps) {
    if (maps.empty()) return raw(key, "[]");
    out_ << key << ":\n";
    for (const auto& m : maps) out_ << "  - " << m << "\n";
    return *this;
  }
  std::string done() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

std::string plant_mode(msg::PlantMode m) {
  switch (m) {
    case msg::PLANT_NORMAL: return "PLANT_NORMAL";
    case msg::PLANT_HOLDING: return "PLANT_HOLDING";
    case msg::PLANT_SAFE: return "PLANT_SAFE";
  }
  return "UNKNOWN(" + std::to_string(static_cast<unsigned>(m)) + ")";
}

std::string sim_command(msg::SimCommand c) {
  switch (c) {
    case msg::SIM_RESET: return "SIM_RESET";
    case msg::SIM_PAUSE: return "SIM_PAUSE";
    case msg::SIM_RESUME: return "SIM_RESUME";
    case msg::SIM_SHUTDOWN: return "SIM_SHUTDOWN";
  }
  return "UNKNOWN(" + std::to_string(static_cast<unsigned>(c)) + ")";
}

}  // namespace

std::string format_utc_ns(long long ns) {
  const long long sec = ns >= 0 ? ns / 1000000000LL : -((-ns + 999999999LL) / 1000000000LL);
  const long long frac = ns - sec * 1000000000LL;
  const std::time_t t = static_cast<std::time_t>(sec);
  std::tm tm{};
  if (gmtime_r(&t, &tm) == nullptr) return "invalid-time";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%09lldZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, frac);
  return buf;
}

std::string to_text(const msg::PlantState& m) {
  return Text()
      .header(m.header())
      .vec("eta", m.eta())
      .vec("eta_dot", m.eta_dot())
      .vec("eta_ddot", m.eta_ddot())
      .vec("u_applied", m.u_applied())
      .seq("applied_command_seq", m.applied_command_seq())
      .str("applied_controller", m.applied_controller().to_string())
      .num("applied_command_age", m.applied_command_age())
      .flag("saturated", m.saturated())
      .done();
}

std::string to_text(const msg::PlantTruth& m) {
  return Text().header(m.header()).vec("delta", m.delta()).done();
}

std::string to_text(const msg::PlantStatus& m) {
  return Text()
      .header(m.header())
      .raw("mode", plant_mode(m.mode()))
      .uint("steps", m.steps())
      .uint("commands_applied", m.commands_applied())
      .uint("commands_rejected", m.commands_rejected())
      .uint("command_deadline_misses", m.command_deadline_misses())
      .num("loop_latency_p50", m.loop_latency_p50())
      .num("loop_latency_p99", m.loop_latency_p99())
      .num("loop_latency_max", m.loop_latency_max())
      .str("owner", m.owner().to_string())
      .uint("owner_changes", m.owner_changes())
      .uint("commands_rejected_stale", m.commands_rejected_stale())
      .str("last_switch_from", m.last_switch_from().to_string())
      .str("last_switch_to", m.last_switch_to().to_string())
      .uint("last_switch_request_id", m.last_switch_request_id())
      .num("last_switch_time", m.last_switch_time())
      .num("last_switch_gap", m.last_switch_gap())
      .num("last_switch_jump", m.last_switch_jump())
      .num("step_change_p50", m.step_change_p50())
      .num("step_change_p99", m.step_change_p99())
      .num("max_command_gap", m.max_command_gap())
      .done();
}

std::string to_text(const msg::ReferenceSegment& m) {
  std::vector<std::string> terms;
  for (const msg::ReferenceTerm& term : m.terms()) {
    terms.push_back("{coordinate: " + std::to_string(term.coordinate()) + ", amplitude: " + number(term.amplitude()) +
                    ", omega: " + number(term.omega()) + ", phase: " + number(term.phase()) +
                    ", decay: " + number(term.decay()) + "}");
  }
  return Text().header(m.header()).num("t_start", m.t_start()).vec("constant", m.constant()).items("terms", terms).done();
}

std::string to_text(const msg::DisturbanceEstimate& m) {
  return Text().header(m.header()).vec("delta_hat", m.delta_hat()).vec("s", m.s()).done();
}

std::string to_text(const msg::ObserverStatus& m) {
  return Text()
      .header(m.header())
      .num("tc1", m.tc1())
      .num("t0", m.t0())
      .num("sigma", m.sigma())
      .str("mode", m.mode().to_string())
      .done();
}

std::string to_text(const msg::ControlCommand& m) {
  return Text()
      .header(m.header())
      .vec("u", m.u())
      .str("controller_id", m.controller_id().to_string())
      .str("law", m.law().to_string())
      .done();
}

std::string to_text(const msg::ControllerStatus& m) {
  return Text()
      .header(m.header())
      .str("controller_id", m.controller_id().to_string())
      .str("law", m.law().to_string())
      .flag("active", m.active())
      .raw("strength", std::to_string(m.strength()))
      .num("rho", m.rho())
      .num("surface_norm", m.surface_norm())
      .num("tc2", m.tc2())
      .num("tc3", m.tc3())
      .num("t0", m.t0())
      .vec("u", m.u())
      .flag("shadow", m.shadow())
      .flag("computing", m.computing())
      .uint("switch_request_id", m.switch_request_id())
      .uint("stalls", m.stalls())
      .num("takeover_time", m.takeover_time())
      .num("reference_time", m.reference_time())
      .done();
}

std::string to_text(const msg::SimControl& m) {
  return Text()
      .header(m.header())
      .raw("command", sim_command(m.command()))
      .uint("new_epoch", m.new_epoch())
      .done();
}

std::string to_text(const msg::SwitchRequest& m) {
  return Text()
      .header(m.header())
      .uint("request_id", m.request_id())
      .str("controller_id", m.controller_id().to_string())
      .done();
}

namespace {
const char* alarm_kind(msg::AlarmKind k) {
  switch (k) {
    case msg::ALARM_DEADLINE_MISS: return "DEADLINE_MISS";
    case msg::ALARM_START_TIMEOUT: return "START_TIMEOUT";
    case msg::ALARM_PROMISE_BROKEN: return "PROMISE_BROKEN";
    case msg::ALARM_CLEARED: return "CLEARED";
    case msg::ALARM_CONFIG_MISMATCH: return "CONFIG_MISMATCH";
  }
  return "UNKNOWN";
}
const char* alarm_cause(msg::AlarmCause c) {
  switch (c) {
    case msg::CAUSE_NONE: return "NONE";
    case msg::CAUSE_LATENCY: return "LATENCY";
    case msg::CAUSE_DISTURBANCE_RATE: return "DISTURBANCE_RATE";
    case msg::CAUSE_SATURATION: return "SATURATION";
    case msg::CAUSE_NOT_STARTED: return "NOT_STARTED";
    case msg::CAUSE_OTHER: return "OTHER";
  }
  return "UNKNOWN";
}
}  // namespace

std::string to_text(const msg::MonitorAlarm& m) {
  return Text()
      .header(m.header())
      .uint("alarm_id", m.alarm_id())
      .raw("kind", alarm_kind(m.kind()))
      .raw("cause", alarm_cause(m.cause()))
      .str("subject", m.subject().to_string())
      .str("writer", m.writer().to_string())
      .num("value", m.value())
      .num("bound", m.bound())
      .num("t_check", m.t_check())
      .str("detail", m.detail().to_string())
      .done();
}

std::string to_text(const msg::EffectiveConfig& m) {
  return Text()
      .header(m.header())
      .raw("fingerprint", config::fingerprint_hex(m.fingerprint()))
      .uint("entry_count", m.entry_count())
      .str("entries", m.entries().to_string())
      .done();
}

}  // namespace skyarm::tools
