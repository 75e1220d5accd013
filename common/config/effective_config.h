#pragma once
/// @file
/// The configuration a process runs with, as flat `key=value` entries, its fingerprint, and the
/// keys on which two processes differ (docs/architecture.md, "Configuration consistency").
///
/// Every process of a loop loads the scenario on its own (`--scenario`). A plant stepped at
/// h = 1 ms and a controller tuned for h = 2 ms, or an observer armed with another Tc1, would fly
/// and break the predefined-time contract without a word. So each process publishes its
/// effective configuration once, and the plant and the monitor compare every other process's
/// with their own.
///
/// What is compared: every key of the scenario, as emit_scenario_yaml writes it (numbers in the
/// shortest text that round-trips exactly, so two values are equal as text iff they are equal
/// as doubles), flattened to dotted keys with list indices (`model.link_mass[1]`,
/// `disturbance[4].terms[1].amplitude`; an 8-entry list is in the order x y z phi theta psi q1
/// q2), and the clock mode (`mode`). Not compared: the scenario's `scenario` name (a label that
/// changes nothing a process computes) and each process's own component config (scheduling,
/// ids, strengths differ between processes by design).
///
/// The fingerprint is FNV-1a (64 bit) over the entries' text, `key=value\n` in order: equal
/// entries give equal fingerprints; a difference in any entry changes it (with the probability
/// of a 64-bit collision, 2^-64, of saying otherwise).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/sim/scenario.h"

namespace skyarm::config {

class EffectiveConfig {
 public:
  using Entry = std::pair<std::string, std::string>;

  EffectiveConfig() = default;
  /// Entries in the order given; keys must be unique (std::invalid_argument names a repeated
  /// one), and neither keys nor values may hold '=' in a key or a newline anywhere.
  explicit EffectiveConfig(std::vector<Entry> entries);

  /// The scenario's keys (as described above) and `mode` ("realtime" | "lockstep").
  static EffectiveConfig of(const sim::Scenario& scenario, const std::string& mode);

  /// Parses text(): one `key=value` per line. Throws std::invalid_argument naming the line for
  /// anything else (a line without '=', an empty key, a repeated key).
  static EffectiveConfig parse(const std::string& text);

  const std::vector<Entry>& entries() const { return entries_; }
  /// `key=value\n` per entry, in order.
  std::string text() const;
  std::uint64_t fingerprint() const;
  /// The fingerprint as 16 lower-case hex digits.
  std::string fingerprint_hex() const;

 private:
  std::vector<Entry> entries_;
};

/// One key on which two configurations differ. A key only one of them has is reported with
/// "(absent)" on the other side.
struct KeyDifference {
  std::string key;
  std::string ours;
  std::string theirs;
};

/// A fingerprint as 16 lower-case hex digits (logs, reports, `skyarm topic echo`).
std::string fingerprint_hex(std::uint64_t fingerprint);

/// Every difference, in `ours`'s key order, then keys only `theirs` has.
std::vector<KeyDifference> differences(const EffectiveConfig& ours, const EffectiveConfig& theirs);

/// "control_period = 0.002 (here 0.001), controller.Tc2 = 3 (here 2)" for the first `max_keys`
/// differences, then "and N more".
std::string describe(const std::vector<KeyDifference>& diffs, std::size_t max_keys = 6);

}  // namespace skyarm::config
