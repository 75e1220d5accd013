/// @file
/// The tools' DDS flags (dds_tool.h).

#include "tools/skyarm/dds_tool.h"

#include <CLI/CLI.hpp>

#include "common/runtime/app.h"
#include "common/runtime/security.h"
#include "common/runtime/topics.h"

namespace skyarm::tools {

void add_dds_tool_options(CLI::App* command, DdsToolOptions* options, bool security) {
  options->profiles = runtime::default_profiles_file();
  options->participant_profile = runtime::profile::kParticipant;
  command->add_option("--domain", options->domain,
                      "DDS domain id, 0..232 (default: env SKYARM_DOMAIN, else ROS_DOMAIN_ID, else 0)")
      ->check(CLI::Range(0, 232));
  command->add_option("--profiles", options->profiles, "Fast DDS XML profiles file")
      ->capture_default_str();
  command
      ->add_option("--participant-profile", options->participant_profile,
                   "participant profile in the profiles file (skyarm_participant_udp: UDPv4 only)")
      ->capture_default_str();
  if (!security) return;
  command
      ->add_option("--security", options->security_flag,
                   "DDS Security keystore directory (env SKYARM_SECURITY), made by `skyarm keystore create`; "
                   "the tool's identity is its participant name (skyarm/topic-echo, skyarm-switch, ...)")
      ->each([options](const std::string&) { options->security_given = true; });
}

std::optional<std::string> DdsToolOptions::security_dir() const {
  return runtime::security::select_security_dir(security_given ? std::optional<std::string>(security_flag)
                                                               : std::nullopt);
}

int DdsToolOptions::resolved_domain() const {
  return domain >= 0 ? domain : runtime::domain_from_environment().value_or(0);
}

runtime::ParticipantOptions DdsToolOptions::participant(const std::string& name) const {
  runtime::ParticipantOptions o;
  o.profiles_file = profiles;
  o.participant_profile = participant_profile;
  o.domain_id = resolved_domain();
  o.name = name;
  o.security_dir = security_dir();
  return o;
}

}  // namespace skyarm::tools
