#pragma once
/// @file
/// How a tool (`skyarm topic ...`, `skyarm switch`, `skyarm play`, the loop-latency baseline
/// in bench/) joins the DDS domain: its flags, resolved into runtime::ParticipantOptions. The
/// participant itself is runtime::Participant, as in every component: the same profiles, the
/// same security (a secured participant on UDPv4 only) and the same discovered graph
/// (Participant::endpoints()).

#include <optional>
#include <string>

#include "common/runtime/participant.h"

namespace CLI {
class App;
}

namespace skyarm::tools {

/// Where and how the tool joins the DDS domain.
struct DdsToolOptions {
  int domain = -1;                  ///< -1: runtime::domain_from_environment(), else 0
  std::string profiles;             ///< default: runtime::default_profiles_file()
  std::string participant_profile;  ///< default: runtime::profile::kParticipant
  std::string security_flag;        ///< --security as given
  bool security_given = false;      ///< --security was on the command line (even empty)

  /// --domain, else runtime::domain_from_environment(), else 0. Throws std::invalid_argument
  /// (exit 2) for a bad SKYARM_DOMAIN / ROS_DOMAIN_ID.
  int resolved_domain() const;

  /// The DDS Security keystore: --security, else SKYARM_SECURITY, else none, exactly as the
  /// components choose it. Throws runtime::security::SecurityError (exit 2) for an empty flag.
  std::optional<std::string> security_dir() const;

  /// The options of a participant named `name` (its keystore identity when secured).
  runtime::ParticipantOptions participant(const std::string& name) const;
};

/// Adds --domain, --profiles, --participant-profile and (unless `security` is false)
/// --security to a subcommand.
void add_dds_tool_options(CLI::App* command, DdsToolOptions* options, bool security = true);

}  // namespace skyarm::tools
