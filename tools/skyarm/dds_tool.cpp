/// @file
/// ToolParticipant: a participant from the XML profiles that keeps the discovered graph.

#include "tools/skyarm/dds_tool.h"

#include <filesystem>
#include <set>
#include <sstream>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include "common/config/config_error.h"
#include "common/runtime/app.h"
#include "common/runtime/security.h"
#include "common/runtime/topics.h"

namespace skyarm::tools {
namespace {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::types::ReturnCode_t;

std::string to_string(const rtps::GuidPrefix_t& prefix) {
  std::ostringstream s;
  s << prefix;
  return s.str();
}

std::string to_string(const rtps::GUID_t& guid) {
  std::ostringstream s;
  s << guid;
  return s.str();
}

double seconds_or_infinite(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return -1.0;
  return static_cast<double>(d.seconds) + 1e-9 * static_cast<double>(d.nanosec);
}

std::string liveliness_name(dds::LivelinessQosPolicyKind kind) {
  switch (kind) {
    case dds::AUTOMATIC_LIVELINESS_QOS: return "automatic";
    case dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS: return "manual_by_participant";
    case dds::MANUAL_BY_TOPIC_LIVELINESS_QOS: return "manual_by_topic";
  }
  return "unknown";
}

}  // namespace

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

void load_profiles_file(const std::string& file) {
  static std::set<std::string> loaded;
  if (loaded.count(file) != 0) return;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw config::ConfigError(file, "--profiles", "no such Fast DDS XML profiles file");
  }
  if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) !=
      ReturnCode_t::RETCODE_OK) {
    throw config::ConfigError(file, "--profiles", "Fast DDS could not load this XML profiles file");
  }
  loaded.insert(file);
}

int DdsToolOptions::resolved_domain() const {
  return domain >= 0 ? domain : runtime::domain_from_environment().value_or(0);
}

ToolParticipant::ToolParticipant(const DdsToolOptions& options, const std::string& name)
    : options_(options) {
  options_.domain = options.resolved_domain();
  load_profiles_file(options_.profiles);
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options_.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw config::ConfigError(options_.profiles, "--participant-profile",
                              "no participant profile named '" + options_.participant_profile + "'");
  }
  qos.name(name);
  // DDS Security as runtime::Participant applies it (common/runtime/security.h).
  std::optional<runtime::security::KeystorePaths> keystore;
  if (const std::optional<std::string> dir = options_.security_dir()) {
    keystore = runtime::security::secure_participant_qos(qos, *dir, name);
  }
  // Discovery callbacks are delivered whatever the mask; data statuses stay with the readers'
  // own listeners.
  participant_ = factory->create_participant(static_cast<dds::DomainId_t>(options_.domain), qos,
                                             this, dds::StatusMask::none());
  if (participant_ == nullptr) {
    throw std::runtime_error("could not create a DDS participant on domain " +
                             std::to_string(options_.domain) + " from profile '" +
                             options_.participant_profile + "'" +
                             (keystore ? ": the security plugins rejected keystore identity '" + keystore->identity +
                                             "' in " + keystore->dir
                                       : std::string()));
  }
  if (keystore) {
    try {
      runtime::security::verify_security_active(*participant_, *keystore);
    } catch (...) {
      factory->delete_participant(participant_);
      participant_ = nullptr;
      throw;
    }
  }
  own_prefix_ = to_string(participant_->guid().guidPrefix);
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  if (subscriber_ == nullptr || publisher_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw std::runtime_error("could not create the tool's DDS subscriber/publisher");
  }
}

ToolParticipant::~ToolParticipant() {
  if (participant_ == nullptr) return;
  participant_->set_listener(nullptr);
  participant_->delete_contained_entities();
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::DataReaderQos ToolParticipant::reader_qos(const std::string& profile) const {
  dds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw config::ConfigError(options_.profiles, profile, "no data reader profile of that name");
  }
  return qos;
}

dds::DataWriterQos ToolParticipant::writer_qos(const std::string& profile) const {
  dds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw config::ConfigError(options_.profiles, profile, "no data writer profile of that name");
  }
  return qos;
}

std::string ToolParticipant::participant_name_locked(const std::string& prefix) const {
  const auto it = participant_names_.find(prefix);
  return it != participant_names_.end() ? it->second : std::string{};
}

std::vector<EndpointInfo> ToolParticipant::endpoints() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<EndpointInfo> out;
  for (const auto& kv : endpoints_) {
    EndpointInfo e = kv.second;
    if (e.participant.empty()) e.participant = participant_name_locked(kv.first.substr(0, kv.first.find('|')));
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<EndpointInfo> ToolParticipant::writers_of(const std::string& topic) const {
  std::vector<EndpointInfo> out;
  for (auto& e : endpoints()) {
    if (e.is_writer && e.topic == topic) out.push_back(std::move(e));
  }
  return out;
}

std::vector<std::string> ToolParticipant::participants() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& kv : participant_names_) out.push_back(kv.second);
  return out;
}

void ToolParticipant::on_participant_discovery(dds::DomainParticipant*,
                                               rtps::ParticipantDiscoveryInfo&& info) {
  const std::string prefix = to_string(info.info.m_guid.guidPrefix);
  if (prefix == own_prefix_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    switch (info.status) {
      case rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT:
        participant_names_[prefix] = info.info.m_participantName.to_string();
        break;
      case rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
        participant_names_.erase(prefix);
        for (auto it = endpoints_.begin(); it != endpoints_.end();) {
          it = it->first.compare(0, prefix.size(), prefix) == 0 ? endpoints_.erase(it) : std::next(it);
        }
        break;
      default:
        break;
    }
  }
  waker_.notify();
}

namespace {

/// The fields a discovered reader or writer proxy has in common (both expose guid(),
/// topicName(), typeName() and m_qos with these policies).
template <typename Proxy>
EndpointInfo endpoint_from(const Proxy& proxy, bool is_writer) {
  EndpointInfo e;
  e.is_writer = is_writer;
  e.topic = proxy.topicName().to_string();
  e.type = proxy.typeName().to_string();
  const auto& q = proxy.m_qos;
  e.reliability = q.m_reliability.kind;
  e.durability = q.m_durability.kind;
  e.ownership = q.m_ownership.kind;
  e.deadline_s = seconds_or_infinite(q.m_deadline.period);
  e.liveliness = liveliness_name(q.m_liveliness.kind);
  e.lease_s = seconds_or_infinite(q.m_liveliness.lease_duration);
  return e;
}

}  // namespace

void ToolParticipant::update_endpoint(const rtps::GUID_t& guid, bool removed, EndpointInfo endpoint) {
  const std::string prefix = to_string(guid.guidPrefix);
  if (prefix == own_prefix_) return;
  const std::string key = prefix + "|" + to_string(guid);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (removed) {
      endpoints_.erase(key);
    } else {
      endpoint.participant = participant_name_locked(prefix);
      endpoints_[key] = std::move(endpoint);
    }
  }
  waker_.notify();
}

void ToolParticipant::on_subscriber_discovery(dds::DomainParticipant*,
                                              rtps::ReaderDiscoveryInfo&& info) {
  update_endpoint(info.info.guid(), info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER,
                  endpoint_from(info.info, /*is_writer=*/false));
}

void ToolParticipant::on_publisher_discovery(dds::DomainParticipant*,
                                             rtps::WriterDiscoveryInfo&& info) {
  EndpointInfo e = endpoint_from(info.info, /*is_writer=*/true);
  e.strength = info.info.m_qos.m_ownershipStrength.value;
  update_endpoint(info.info.guid(), info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER,
                  std::move(e));
}

}  // namespace skyarm::tools
