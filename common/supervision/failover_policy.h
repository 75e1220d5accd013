#pragma once
/// @file
/// Which controller may write the command stream (docs/failover.md).
///
/// The plant's command reader is EXCLUSIVE (deploy/qos/skyarm_profiles.xml): it applies the
/// strongest live writer, and the stream passes to the next strongest about one DEADLINE (5 ms)
/// after the owner's last command. That is right for a hot standby of the SAME law (it shadows
/// the owner on the same inputs, so its command continues the owner's), and wrong for a
/// controller of ANOTHER law: FTSMC and PT-AFTSMC command forces thousands of N apart on the same
/// state, and a scheduling hiccup of the owner (or an early deadline event of the middleware)
/// would hand the aircraft to another law for a step. So a controller writes only when
/// FailoverPolicy::decide says so:
///   1. it is the owner (the plant's newest state applied its command);
///   2. it is the strongest live controller (no live peer is stronger) AND the loop has not
///      closed yet, or it was never outranked (the configured owner: it takes the stream from
///      whichever weaker controller's command closed the loop), or `skyarm switch` named it
///      (on_switch_request; the switch raises its strength). Being the strongest because a stronger peer vanished is not enough: it then
///      waits like any other standby (rules 4-5), so it cannot take the stream from a live
///      same-law hot standby that already took over;
///   3. the plant applies the safe action (nobody's command);
///   4. the owner runs the same law (hot standby: writes in shadow, takes over at the DEADLINE);
///   5. the owner runs another law (or is unknown) and it has been silent for confirm_time on
///      both clocks: the command the plant applies is older than confirm_time (plant clock) and
///      no status of the owner arrived for as long (this controller's clock). A starved owner
///      whose late commands still arrive is not silent.
/// Otherwise it computes (shadow mode) and withholds its command. An owner that comes back
/// takes the stream back (it is stronger), and rule 5 stops holding at once.
///
/// Time is a monotonic time point as a duration since an arbitrary epoch (the caller's clock).

#include <chrono>
#include <map>
#include <string>

namespace skyarm::supervision {

using Duration = std::chrono::nanoseconds;

struct FailoverConfig {
  Duration peer_timeout = std::chrono::milliseconds(100);  ///< a peer silent this long is gone
  Duration confirm_time = std::chrono::milliseconds(20);   ///< other-law takeover after this silence
};

/// Why decide() lets a controller write (or not).
enum class WriteReason {
  kOwner,            ///< the plant applies its commands
  kStrongest,        ///< no live peer is stronger
  kPlantSafe,        ///< the plant applies its safe action
  kSameLaw,          ///< hot standby of the owner's law
  kConfirmedSilence, ///< the owner (another law) silent for confirm_time
  kWithheld,         ///< standby of another law, owner live: computes, does not write
};

const char* to_string(WriteReason r);

struct Decision {
  bool write = false;
  WriteReason reason = WriteReason::kWithheld;
};

struct Peer {
  std::string law;
  int strength = 0;
  Duration last_seen{0};
};

class FailoverPolicy {
 public:
  /// The plant's applied_controller while it applies its safe action.
  static constexpr const char* kSafeAction = "safe_action";

  /// Throws std::invalid_argument (naming the value) unless 0 < confirm_time < peer_timeout:
  /// a stronger peer counts as gone after peer_timeout (rule 2), so a longer confirm_time
  /// would never be the one that decides.
  FailoverPolicy(std::string self_id, std::string self_law, int strength, FailoverConfig config);

  void set_strength(int strength) { strength_ = strength; }
  /// `skyarm switch` named this controller: rule 2 applies while it is the strongest.
  void on_switch_request() { requested_ = true; }
  int strength() const { return strength_; }
  const std::string& id() const { return id_; }

  /// A status from another controller (own statuses are ignored).
  void on_peer(const std::string& id, const std::string& law, int strength, Duration now);
  const std::map<std::string, Peer>& peers() const { return peers_; }

  /// No peer stronger than this controller published within peer_timeout + extra.
  bool strongest(Duration now, Duration extra = Duration{0}) const;
  /// The largest strength among peers live within peer_timeout + extra (-1: none).
  int strongest_live_peer(Duration now, Duration extra = Duration{0}) const;
  /// The largest strength known (own included), live or not.
  int max_known_strength() const;
  /// Whether every known peer has a strength below this one (switch: already the strongest).
  bool above_all_known() const;

  /// May this controller write the command it computed for the plant state that named
  /// `applied` (PlantState.applied_controller; "" before the plant applied anything) with
  /// `applied_age` (PlantState.applied_command_age)? See the file comment.
  Decision decide(const std::string& applied, Duration applied_age, Duration now) const;

  const FailoverConfig& config() const { return config_; }

 private:
  std::string id_, law_;
  int strength_;
  bool requested_ = false;
  bool outranked_ = false;  // a stronger peer was seen
  FailoverConfig config_;
  std::map<std::string, Peer> peers_;
};

}  // namespace skyarm::supervision
