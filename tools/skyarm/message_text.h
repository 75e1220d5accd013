#pragma once
/// @file
/// Human-readable text of every SkyArm message, for `skyarm topic echo`.
///
/// The output is YAML (one key per line, vectors as flow lists, doubles with 9 significant
/// digits), so a sample can be read by eye or piped into a YAML parser. The header's
/// `publish_time_ns` is also shown as UTC ISO 8601 and the input sequence numbers that are
/// kNoInput print as `null`. Enumerations print by name; an out-of-range value (a sample from
/// a newer IDL) prints as `UNKNOWN(<n>)` rather than being hidden.

#include <string>

#include "idl/skyarm.h"

namespace skyarm::tools {

std::string to_text(const msg::PlantState& m);
std::string to_text(const msg::PlantTruth& m);
std::string to_text(const msg::PlantStatus& m);
std::string to_text(const msg::ReferenceSegment& m);
std::string to_text(const msg::DisturbanceEstimate& m);
std::string to_text(const msg::ObserverStatus& m);
std::string to_text(const msg::ControlCommand& m);
std::string to_text(const msg::ControllerStatus& m);
std::string to_text(const msg::SimControl& m);
std::string to_text(const msg::SwitchRequest& m);
std::string to_text(const msg::MonitorAlarm& m);
std::string to_text(const msg::EffectiveConfig& m);

/// `2026-12-14T05:32:33.123456789Z`.
std::string format_utc_ns(long long ns_since_epoch);

}  // namespace skyarm::tools
