#pragma once
/// @file
/// Configuration consistency across processes (docs/architecture.md, "Configuration
/// consistency"): every process publishes its effective configuration once on
/// skyarm/config/effective (ConfigAnnouncement); the plant reads every other process's and
/// compares it with its own (ConfigCheck), and so does the monitor (through its DDS-free core,
/// so that `skyarm recheck` finds the same from a recording).
///
/// A process creates its ConfigAnnouncement before its other endpoints: a participant processes
/// another's endpoint announcements in order, so once the plant has matched any endpoint of a
/// process it has discovered that process's configuration writer too, and
/// ConfigCheck::complete() (every matched configuration writer's sample received) means the
/// plant has every configuration of the processes it waited for.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/config/effective_config.h"
#include "common/runtime/participant.h"

namespace skyarm::runtime {

/// msg::EffectiveConfig <-> config::EffectiveConfig. to_msg leaves `entries` empty (the
/// fingerprint alone) when the text exceeds the IDL bound, and says so in `*truncated`.
msg::EffectiveConfig to_msg(const config::EffectiveConfig& c, const std::string& source_id, bool* truncated);
/// Throws std::invalid_argument (bad text) for a sample a peer should never send.
config::EffectiveConfig from_msg(const msg::EffectiveConfig& m);

class ConfigAnnouncement {
 public:
  /// Publishes `config` as `source_id`'s, once; a late reader gets it from the writer's
  /// transient-local history for as long as this object lives.
  ConfigAnnouncement(Participant& participant, ClockMode mode, const std::string& source_id,
                     const config::EffectiveConfig& config);
  std::uint64_t fingerprint() const { return fingerprint_; }

 private:
  Writer<msg::EffectiveConfig> writer_;
  std::uint64_t fingerprint_ = 0;
};

/// What ConfigCheck knows of one other process.
struct ConfigVerdict {
  std::string source;
  std::uint64_t fingerprint = 0;
  bool matches = true;
  bool keys_known = true;  ///< false: the peer sent its fingerprint only (entries too long)
  std::vector<config::KeyDifference> differences;
  /// "'controller/x' runs with another configuration than <own>: control_period = 0.002 (here 0.001)".
  std::string describe(const std::string& own_source) const;
};

class ConfigCheck {
 public:
  ConfigCheck(Participant& participant, ClockMode mode, std::string own_source, config::EffectiveConfig own,
              Waker* waker);

  /// Takes what arrived. Returns the verdicts of processes heard from for the first time, or
  /// whose configuration changed (a restarted process). A sample that cannot be read is
  /// logged and counted (rejected()), never thrown.
  std::vector<ConfigVerdict> poll();

  /// Every matched configuration writer's sample has arrived (own included).
  bool complete() const;
  /// Deletes the reader and creates it anew: every writer's transient-local history is
  /// delivered again (what the verdicts already hold is kept). For a wait that stays incomplete
  /// although every other endpoint matched: a sample the middleware never delivered to the old
  /// reader reaches the new one (docs/decisions.md, the event writers).
  void reread();
  /// "3 sample(s) from 4 matched writer(s); heard from 'controller/x', 'observer', 'plant'":
  /// with the participants discovered, it names a process whose sample has not arrived.
  std::string progress() const;
  /// Matched configuration writers (own included) and samples received.
  int writers() const { return reader_->matched(); }
  std::uint64_t received() const { return received_; }
  std::uint64_t rejected() const { return rejected_; }
  const std::map<std::string, ConfigVerdict>& verdicts() const { return verdicts_; }
  /// Verdict of `source`, or nullptr if it has not been heard from.
  const ConfigVerdict* find(const std::string& source) const;

 private:
  std::string own_source_;
  config::EffectiveConfig own_;
  std::uint64_t own_fingerprint_;
  Participant& participant_;
  ClockMode mode_;
  Waker* waker_;
  std::unique_ptr<Reader<msg::EffectiveConfig>> reader_;
  std::vector<msg::EffectiveConfig> scratch_;
  std::map<std::string, ConfigVerdict> verdicts_;
  bool own_received_ = false;
  std::uint64_t received_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace skyarm::runtime
