#pragma once
/// @file
/// Latency-injection configuration: what the netem transport decorator does to outgoing
/// datagrams, parsed from one spec string (CLI option `--netem SPEC` or the environment
/// variable SKYARM_NETEM), so a process is slowed without recompiling.
///
/// Spec grammar: comma-separated `key=value` fields, no spaces, every key at most once except
/// `dst` (repeat it for a destination list). An empty spec is valid and means "no shaping"
/// (the decorated UDPv4 transport is still installed, so a 0 ms run uses the same transport
/// as the others).
///
///   delay=<duration>       fixed one-way delay added to each matching datagram     [0]
///   jitter=<duration>      spread around `delay` (see dist)                         [0]
///   dist=uniform|normal    uniform: delay + U[-jitter, +jitter] (needs jitter <= delay);
///                          normal: delay + N(0, jitter^2), clamped at 0             [uniform]
///   loss=<fraction>|<p>%   probability each matching datagram is dropped, in [0, 1] [0]
///   dst=<addr>[/<bits>][:<port>] | *:<port> | :<port>
///                          only datagrams to matching destinations are shaped; others go out
///                          untouched. Repeatable; no dst = every destination.
///   seed=<uint64>          random seed (deterministic default)                      [1]
///   reorder=true|false     false: a datagram never overtakes an earlier one to the same
///                          destination (due = max(draw, previous due)); true: jitter may
///                          reorder, as on a real network and in Linux netem         [true]
///   limit=<count>          max datagrams waiting in the delay queue                 [10000]
///   limit_bytes=<count>    max payload bytes waiting in the delay queue          [33554432]
///
/// Durations are a non-negative decimal number with a unit: ns, us, ms or s (e.g. 5ms, 0.5ms,
/// 250us). A bare number is rejected (the unit is the most common typo). delay + jitter must
/// not exceed 60 s (larger values are typos: the participant lease is 20 s).
/// `reorder` is a boolean as in every configuration file (config::parse_boolean: true, True,
/// TRUE, false, False, FALSE; not 1/0 or yes/no).
///
/// Example: `delay=5ms,jitter=1ms,dist=normal,loss=0.02,dst=127.0.0.1:7412,seed=1`.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/config/config_error.h"

namespace skyarm::netem {

/// The environment variable read by select_netem_config().
inline constexpr const char* kNetemEnvironmentVariable = "SKYARM_NETEM";
/// Default seed: runs are reproducible unless the user asks otherwise.
inline constexpr std::uint64_t kDefaultSeed = 1;
inline constexpr std::size_t kDefaultLimitDatagrams = 10000;
inline constexpr std::size_t kDefaultLimitBytes = 32u * 1024u * 1024u;
/// delay + jitter above this is rejected as a typo.
inline constexpr std::chrono::nanoseconds kMaxDelay = std::chrono::seconds(60);

/// A bad spec: `file()` is the source ("--netem", "SKYARM_NETEM" or "netem spec"), `key()` the
/// field, `problem()` names the value and the rule. Callers map it to exit code 2 like any
/// other ConfigError.
class NetemConfigError : public config::ConfigError {
 public:
  using config::ConfigError::ConfigError;
};

enum class JitterDistribution { kUniform, kNormal };

/// One destination selector: an IPv4 prefix (prefix_length 0 = any address) and a UDP port
/// (0 = any port).
struct DestinationFilter {
  std::array<std::uint8_t, 4> address{};
  int prefix_length = 0;
  std::uint16_t port = 0;

  /// True if the IPv4 address (network order bytes) and port fall under this filter.
  bool matches(const std::array<std::uint8_t, 4>& ipv4, std::uint32_t udp_port) const;
  /// The spec form: "127.0.0.1:7411", "10.0.0.0/24", "*:7411".
  std::string to_string() const;
};

struct NetemConfig {
  std::chrono::nanoseconds delay{0};
  std::chrono::nanoseconds jitter{0};
  JitterDistribution distribution = JitterDistribution::kUniform;
  double loss = 0.0;                         ///< drop probability per matching datagram
  std::vector<DestinationFilter> destinations;  ///< empty = every destination
  std::uint64_t seed = kDefaultSeed;
  bool reorder = true;
  std::size_t limit_datagrams = kDefaultLimitDatagrams;
  std::size_t limit_bytes = kDefaultLimitBytes;

  /// True if any datagram can be delayed or dropped (otherwise the decorator is a pass-through).
  bool shapes_traffic() const {
    return delay.count() > 0 || jitter.count() > 0 || loss > 0.0;
  }
  /// True if the destination (IPv4 bytes, port) is shaped: no filters, or one matches.
  bool applies_to(const std::array<std::uint8_t, 4>& ipv4, std::uint32_t udp_port) const;
};

/// Strict parse of a spec string (grammar above). Throws NetemConfigError(source, field,
/// problem) on an unknown or repeated field, a malformed value or a broken rule.
NetemConfig parse_netem_spec(const std::string& spec, const std::string& source = "netem spec");

/// One line saying what is applied, e.g. "delay=5ms jitter=1ms dist=normal loss=0.02
/// dst=[127.0.0.1:7412] reorder=true seed=1 limit=10000 datagrams/33554432 bytes". Log it at
/// start (the runtime owns the logger).
std::string describe(const NetemConfig& config);

/// The spec in force for this process: the CLI value if given (source "--netem"), otherwise
/// SKYARM_NETEM if set (an empty variable counts as unset), otherwise nullopt (no latency
/// injection, the normal transports). Throws NetemConfigError naming the source.
std::optional<NetemConfig> select_netem_config(const std::optional<std::string>& cli_spec);

}  // namespace skyarm::netem
