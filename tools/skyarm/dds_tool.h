#pragma once
/// @file
/// The participant behind `skyarm topic ...` (and the loop-latency baseline in bench/): a raw
/// Fast DDS DomainParticipant made from the same XML profiles as the components, with a
/// DomainParticipantListener of its own that keeps the discovered graph (participants,
/// writers, readers, with the QoS that decides matching).
///
/// Why not runtime::Participant: that class keeps its DomainParticipantListener private (it
/// records participant names only), and the topic tools need on_publisher_discovery /
/// on_subscriber_discovery, which Fast DDS delivers only to the participant's one listener.
/// Everything else (profile names, topic table, Waker, error types) is the runtime's.
///
/// Discovery callbacks run on Fast DDS's threads: they only update the graph under a mutex
/// and notify the Waker.

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <fastdds/dds/core/policy/QosPolicies.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include "common/runtime/waker.h"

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
};

/// Adds --domain, --profiles, --participant-profile and (unless `security` is false)
/// --security to a subcommand.
void add_dds_tool_options(CLI::App* command, DdsToolOptions* options, bool security = true);

/// One remote endpoint as discovery reports it.
struct EndpointInfo {
  bool is_writer = false;
  std::string topic;
  std::string type;
  std::string participant;  ///< the remote participant's name ("" until it is known)
  eprosima::fastdds::dds::ReliabilityQosPolicyKind reliability =
      eprosima::fastdds::dds::BEST_EFFORT_RELIABILITY_QOS;
  eprosima::fastdds::dds::DurabilityQosPolicyKind durability =
      eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS;
  eprosima::fastdds::dds::OwnershipQosPolicyKind ownership =
      eprosima::fastdds::dds::SHARED_OWNERSHIP_QOS;
  std::uint32_t strength = 0;   ///< writers: OWNERSHIP_STRENGTH
  double deadline_s = -1.0;     ///< < 0: infinite
  std::string liveliness;       ///< "automatic" | "manual_by_participant" | "manual_by_topic"
  double lease_s = -1.0;        ///< < 0: infinite
};

/// Loads the XML profiles file into the process's DomainParticipantFactory (once per file),
/// after checking it exists. Throws config::ConfigError (exit 2) if it does not.
void load_profiles_file(const std::string& file);

class ToolParticipant : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  /// Creates the participant from `options.participant_profile` with the given name, plus one
  /// subscriber and one publisher. Throws config::ConfigError for a missing file or profile,
  /// std::runtime_error if Fast DDS refuses.
  ToolParticipant(const DdsToolOptions& options, const std::string& name);
  ~ToolParticipant() override;
  ToolParticipant(const ToolParticipant&) = delete;
  ToolParticipant& operator=(const ToolParticipant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* native() const { return participant_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  const DdsToolOptions& options() const { return options_; }

  /// QoS of a reader / writer profile; ConfigError naming the profile and file if missing.
  eprosima::fastdds::dds::DataReaderQos reader_qos(const std::string& profile) const;
  eprosima::fastdds::dds::DataWriterQos writer_qos(const std::string& profile) const;

  /// Remote endpoints known now (this participant's own are excluded).
  std::vector<EndpointInfo> endpoints() const;
  /// Remote writers of `topic` known now.
  std::vector<EndpointInfo> writers_of(const std::string& topic) const;
  /// Names of remote participants known now.
  std::vector<std::string> participants() const;

  /// Notified on every discovery change.
  runtime::Waker& waker() { return waker_; }

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;

 private:
  /// Adds, replaces or (removed) erases a discovered endpoint; ignores this tool's own.
  void update_endpoint(const eprosima::fastrtps::rtps::GUID_t& guid, bool removed, EndpointInfo endpoint);
  std::string participant_name_locked(const std::string& prefix) const;

  DdsToolOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  std::string own_prefix_;
  runtime::Waker waker_;
  mutable std::mutex mutex_;
  std::map<std::string, std::string> participant_names_;  // guid prefix -> name
  std::map<std::string, EndpointInfo> endpoints_;         // endpoint guid -> info
};

}  // namespace skyarm::tools
