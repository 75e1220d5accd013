#include "common/runtime/participant.h"

#include <algorithm>
#include <fstream>
#include <set>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <spdlog/spdlog.h>

#include "common/netem/latency_injection.h"
#include "common/runtime/contract_filter.h"
#include "common/runtime/decimate_filter.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/security.h"

namespace skyarm::runtime {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

std::string rc_name(const ReturnCode_t& rc) {
  switch (rc()) {
    case ReturnCode_t::RETCODE_OK: return "OK";
    case ReturnCode_t::RETCODE_ERROR: return "ERROR";
    case ReturnCode_t::RETCODE_UNSUPPORTED: return "UNSUPPORTED";
    case ReturnCode_t::RETCODE_BAD_PARAMETER: return "BAD_PARAMETER";
    case ReturnCode_t::RETCODE_PRECONDITION_NOT_MET: return "PRECONDITION_NOT_MET";
    case ReturnCode_t::RETCODE_OUT_OF_RESOURCES: return "OUT_OF_RESOURCES";
    case ReturnCode_t::RETCODE_NOT_ENABLED: return "NOT_ENABLED";
    case ReturnCode_t::RETCODE_IMMUTABLE_POLICY: return "IMMUTABLE_POLICY";
    case ReturnCode_t::RETCODE_INCONSISTENT_POLICY: return "INCONSISTENT_POLICY";
    case ReturnCode_t::RETCODE_ALREADY_DELETED: return "ALREADY_DELETED";
    case ReturnCode_t::RETCODE_TIMEOUT: return "TIMEOUT";
    case ReturnCode_t::RETCODE_NO_DATA: return "NO_DATA";
    case ReturnCode_t::RETCODE_ILLEGAL_OPERATION: return "ILLEGAL_OPERATION";
    default: return "code " + std::to_string(rc());
  }
}

/// Fast DDS ignores errors in an XML file at participant creation; loading it explicitly gives
/// a return code. Each file is loaded once per process (the factory keeps the profiles).
void load_profiles_once(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(path)) return;
  if (path.empty()) throw ProfileError("no QoS profiles file given (--profiles)");
  std::ifstream probe(path);
  if (!probe) throw ProfileError("QoS profiles file '" + path + "': cannot be read");
  const ReturnCode_t rc = dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path);
  if (rc != ReturnCode_t::RETCODE_OK) {
    throw ProfileError("QoS profiles file '" + path + "': Fast DDS rejected it (" + rc_name(rc) +
                       "); see the XML parser's messages above");
  }
  loaded.insert(path);
}

}  // namespace

const char* qos_policy_name(std::uint32_t id) {
  switch (id) {
    case dds::DURABILITY_QOS_POLICY_ID: return "DURABILITY";
    case dds::DEADLINE_QOS_POLICY_ID: return "DEADLINE";
    case dds::LATENCYBUDGET_QOS_POLICY_ID: return "LATENCY_BUDGET";
    case dds::OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP";
    case dds::LIVELINESS_QOS_POLICY_ID: return "LIVELINESS";
    case dds::RELIABILITY_QOS_POLICY_ID: return "RELIABILITY";
    case dds::DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATION_ORDER";
    case dds::HISTORY_QOS_POLICY_ID: return "HISTORY";
    case dds::RESOURCELIMITS_QOS_POLICY_ID: return "RESOURCE_LIMITS";
    case dds::PRESENTATION_QOS_POLICY_ID: return "PRESENTATION";
    case dds::PARTITION_QOS_POLICY_ID: return "PARTITION";
    case dds::DATAREPRESENTATION_QOS_POLICY_ID: return "DATA_REPRESENTATION";
    case dds::TYPECONSISTENCYENFORCEMENT_QOS_POLICY_ID: return "TYPE_CONSISTENCY";
    case dds::INVALID_QOS_POLICY_ID: return "none";
    default: return "other";
  }
}

class Participant::DiscoveryListener : public dds::DomainParticipantListener {
 public:
  explicit DiscoveryListener(Participant* owner) : owner_(owner) {}
  void on_participant_discovery(dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    std::ostringstream guid;
    guid << info.info.m_guid.guidPrefix;
    const std::string name = info.info.m_participantName.to_string();
    {
      std::lock_guard<std::mutex> lock(owner_->discovered_mutex_);
      auto& d = owner_->discovered_;
      auto it = std::find_if(d.begin(), d.end(), [&](const auto& p) { return p.first == guid.str(); });
      if (info.status == Status::DISCOVERED_PARTICIPANT) {
        if (it == d.end()) d.emplace_back(guid.str(), name);
      } else if (info.status == Status::REMOVED_PARTICIPANT ||
                 info.status == Status::DROPPED_PARTICIPANT) {
        if (it != d.end()) d.erase(it);
        auto& a = owner_->authorized_;
        a.erase(std::remove(a.begin(), a.end(), guid.str()), a.end());
        // Its endpoints go with it, whether or not a REMOVED_* was reported for each.
        auto& e = owner_->endpoints_;
        for (auto eit = e.begin(); eit != e.end();) {
          if (eit->first.guidPrefix == info.info.m_guid.guidPrefix) eit = e.erase(eit);
          else ++eit;
        }
      }
    }
    owner_->discovery_waker_.notify();
  }
  void on_publisher_discovery(dds::DomainParticipant* p,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    RemoteEndpoint e = endpoint_from(info.info, /*is_writer=*/true);
    e.strength = info.info.m_qos.m_ownershipStrength.value;
    update(p, info.info.guid(), info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::REMOVED_WRITER,
           std::move(e));
  }
  void on_subscriber_discovery(dds::DomainParticipant* p,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    update(p, info.info.guid(), info.status == eprosima::fastrtps::rtps::ReaderDiscoveryInfo::REMOVED_READER,
           endpoint_from(info.info, /*is_writer=*/false));
  }
  // Secured participants only: every remote participant's authentication result.
  void onParticipantAuthentication(
      dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHENTICATION_STATUS;
    std::ostringstream guid;
    guid << info.guid.guidPrefix;
    if (info.status == Status::AUTHORIZED_PARTICIPANT) {
      spdlog::debug("security: participant {} authenticated", guid.str());
      {
        std::lock_guard<std::mutex> lock(owner_->discovered_mutex_);
        auto& a = owner_->authorized_;
        if (std::find(a.begin(), a.end(), guid.str()) == a.end()) a.push_back(guid.str());
      }
      owner_->discovery_waker_.notify();
    } else {
      spdlog::warn("security: participant {} REJECTED (authentication or permissions failed)", guid.str());
    }
  }

 private:
  /// The fields a discovered reader or writer proxy has in common (both expose guid(),
  /// topicName(), typeName() and m_qos with these policies).
  template <typename Proxy>
  static RemoteEndpoint endpoint_from(const Proxy& proxy, bool is_writer) {
    RemoteEndpoint e;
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
  static double seconds_or_infinite(const eprosima::fastrtps::Duration_t& d) {
    if (d == eprosima::fastrtps::c_TimeInfinite) return -1.0;
    return static_cast<double>(d.seconds) + 1e-9 * static_cast<double>(d.nanosec);
  }
  static const char* liveliness_name(dds::LivelinessQosPolicyKind kind) {
    switch (kind) {
      case dds::AUTOMATIC_LIVELINESS_QOS: return "automatic";
      case dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS: return "manual_by_participant";
      case dds::MANUAL_BY_TOPIC_LIVELINESS_QOS: return "manual_by_topic";
    }
    return "unknown";
  }
  /// Adds, replaces or (removed) erases a remote endpoint; ignores this participant's own.
  void update(dds::DomainParticipant* p, const eprosima::fastrtps::rtps::GUID_t& guid, bool removed,
              RemoteEndpoint endpoint) {
    if (p != nullptr && guid.guidPrefix == p->guid().guidPrefix) return;
    {
      std::lock_guard<std::mutex> lock(owner_->discovered_mutex_);
      if (removed) {
        owner_->endpoints_.erase(guid);
      } else {
        owner_->endpoints_[guid] = std::move(endpoint);
      }
    }
    owner_->discovery_waker_.notify();
  }

  Participant* owner_;
};

Participant::Participant(const ParticipantOptions& options) : options_(options) {
  if (options_.domain_id < 0 || options_.domain_id > 232) {
    throw ProfileError("domain id " + std::to_string(options_.domain_id) +
                       ": must be in [0, 232] (RTPS port mapping)");
  }
  load_profiles_once(options_.profiles_file);
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options_.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw ProfileError("participant profile '" + options_.participant_profile + "' not found in '" +
                       options_.profiles_file + "'");
  }
  if (!options_.name.empty()) qos.name(options_.name);
  if (options_.netem) {
    // The transport logs its configuration when the participant creates it, and a summary of
    // what it did when the participant is deleted (spdlog loggers are thread-safe).
    netem::apply_latency_injection(qos, *options_.netem,
                                   [](const std::string& line) { spdlog::info("{}", line); });
  }
  // UDPv4 only: without shared memory at all, or secured on the builtin transports. Security
  // turns data sharing off, and then a reader on the same host that announces both builtin
  // transports receives every sample twice (shared memory and UDPv4) and decrypts both: 187 %
  // against 138 % of one core for the secured loop (docs/security.md, "What protection
  // costs"). UDPv4 is the one transport every SkyArm participant has (the monitor, the
  // recorder, containers and namespaces use UDPv4 only). A profile's own transports are kept.
  const bool secured_builtin = options_.security_dir && qos.transport().use_builtin_transports &&
                               qos.transport().user_transports.empty();
  if (!options_.netem && (!options_.shared_memory || secured_builtin)) {
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.clear();
    qos.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
    spdlog::info(!options_.shared_memory ? "no shared memory: UDPv4 only, data sharing off"
                                         : "secured: UDPv4 only (each sample received and decrypted once)");
  }
  std::optional<security::KeystorePaths> keystore;  // DDS Security (security.h)
  if (options_.security_dir) keystore = security::secure_participant_qos(qos, *options_.security_dir, options_.name);
  if (options_.customize_qos) options_.customize_qos(qos);
  listener_ = std::make_unique<DiscoveryListener>(this);
  // The participant listener handles no entity status (StatusMask::none): every writer and
  // reader has its own listener (upstream #3423). Discovery callbacks are not masked.
  {
    // Fast DDS's threads (event, flow controller, discovery, receive) inherit dds_priority
    // (scheduling.h); the loop's readers raise their delivery threads again.
    DdsThreadPriority dds_threads;
    participant_ = factory->create_participant(static_cast<dds::DomainId_t>(options_.domain_id), qos,
                                               listener_.get(), dds::StatusMask::none());
  }
  if (!participant_) {
    throw DdsError("create_participant failed (domain " + std::to_string(options_.domain_id) +
                   ", profile '" + options_.participant_profile + "')" +
                   (keystore ? ": the security plugins rejected keystore identity '" + keystore->identity +
                                   "' in " + keystore->dir + " (see Fast DDS's messages above)"
                             : std::string()));
  }
  if (keystore) {
    try {
      spdlog::info("{}", security::verify_security_active(*participant_, *keystore));
    } catch (...) {
      factory->delete_participant(participant_);
      throw;
    }
  }
  // Before any writer: a writer evaluates a reader's filter only if it knows the class.
  if (!register_decimate_filter(participant_)) {
    spdlog::warn("content filter {} not registered: readers that decimate filter on arrival", kDecimateFilter);
  }
  if (!register_contract_filter(participant_)) {
    spdlog::warn("content filter {} not registered: the monitor's status reader filters on arrival", kContractFilter);
  }
  publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT, nullptr,
                                              dds::StatusMask::none());
  if (!publisher_) {
    factory->delete_participant(participant_);
    throw DdsError("create_publisher failed (participant '" + options_.name + "')");
  }
  subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT, nullptr,
                                                dds::StatusMask::none());
  if (!subscriber_) {
    participant_->delete_publisher(publisher_);
    factory->delete_participant(participant_);
    throw DdsError("create_subscriber failed (participant '" + options_.name + "')");
  }
}

Participant::~Participant() {
  // Reverse order of creation: subscriber, publisher, topics, participant.
  bool leaked = false;
  if (subscriber_ && participant_->delete_subscriber(subscriber_) != ReturnCode_t::RETCODE_OK) leaked = true;
  if (publisher_ && participant_->delete_publisher(publisher_) != ReturnCode_t::RETCODE_OK) leaked = true;
  for (auto it = filtered_topics_.rbegin(); it != filtered_topics_.rend(); ++it) {
    if (participant_->delete_contentfilteredtopic(*it) != ReturnCode_t::RETCODE_OK) leaked = true;
  }
  for (auto it = topics_.rbegin(); it != topics_.rend(); ++it) {
    if (participant_->delete_topic(*it) != ReturnCode_t::RETCODE_OK) leaked = true;
  }
  if (leaked) {
    spdlog::error("participant '{}': endpoints still alive at teardown (destroy readers/writers "
                  "before their participant); deleting contained entities",
                  options_.name);
    participant_->delete_contained_entities();
  }
  participant_->set_listener(nullptr);
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

dds::Topic* Participant::topic(const char* name, dds::TypeSupport type) {
  for (dds::Topic* t : topics_) {
    if (t->get_name() == name) return t;
  }
  if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(std::string("register_type '") + type.get_type_name() + "' failed for topic " + name);
  }
  dds::Topic* t = participant_->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError(std::string("create_topic failed: ") + name);
  topics_.push_back(t);
  return t;
}

ReaderFilter ReaderFilter::every(std::uint32_t n) {
  if (n <= 1) return {};
  return {kDecimateFilter, decimate_expression(n), "every_" + std::to_string(n)};
}

ReaderFilter ReaderFilter::contract_changes(std::uint32_t refresh) {
  if (refresh < 1) throw std::invalid_argument("ReaderFilter::contract_changes: the refresh must be at least 1");
  return {kContractFilter, contract_expression(refresh), "contract_changes_" + std::to_string(refresh)};
}

dds::ContentFilteredTopic* Participant::filtered_topic(const char* name, dds::TypeSupport type,
                                                       const ReaderFilter& filter) {
  const std::string filtered = std::string(name) + "/" + filter.suffix;
  for (dds::ContentFilteredTopic* t : filtered_topics_) {
    if (t->get_name() == filtered) return t;
  }
  dds::ContentFilteredTopic* t = participant_->create_contentfilteredtopic(
      filtered, topic(name, type), filter.expression, {}, filter.filter_class);
  if (!t) throw DdsError("create_contentfilteredtopic failed: " + filtered);
  filtered_topics_.push_back(t);
  return t;
}

dds::DataWriterQos Participant::writer_qos(const std::string& profile_name) const {
  dds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile_name, qos) != ReturnCode_t::RETCODE_OK) {
    throw ProfileError("data_writer profile '" + profile_name + "' not found in '" +
                       options_.profiles_file + "'");
  }
  return qos;
}

dds::DataReaderQos Participant::reader_qos(const std::string& profile_name) const {
  dds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile_name, qos) != ReturnCode_t::RETCODE_OK) {
    throw ProfileError("data_reader profile '" + profile_name + "' not found in '" +
                       options_.profiles_file + "'");
  }
  return qos;
}

std::vector<std::string> Participant::discovered_participants() const {
  std::lock_guard<std::mutex> lock(discovered_mutex_);
  std::vector<std::string> names;
  for (const auto& p : discovered_) names.push_back(p.second.empty() ? p.first : p.second);
  return names;
}

std::vector<Participant::Peer> Participant::peers() const {
  std::lock_guard<std::mutex> lock(discovered_mutex_);
  const bool secured = options_.security_dir.has_value();
  const auto authorized = [&](const std::string& g) {
    return !secured || std::find(authorized_.begin(), authorized_.end(), g) != authorized_.end();
  };
  std::vector<Peer> out;
  for (const auto& [g, name] : discovered_) out.push_back({name.empty() ? g : name, g, authorized(g)});
  for (const auto& g : authorized_) {
    if (std::none_of(discovered_.begin(), discovered_.end(), [&](const auto& d) { return d.first == g; })) {
      out.push_back({g + " (authorized, no discovery report)", g, true});
    }
  }
  return out;
}

std::string Participant::guid() const {
  std::ostringstream s;
  s << participant_->guid().guidPrefix;
  return s.str();
}

std::string Participant::describe_peers() const {
  std::string s;
  for (const auto& p : peers()) {
    if (!s.empty()) s += ", ";
    s += p.name;
    if (p.name != p.guid) s += " " + p.guid;
    if (options_.security_dir) s += p.authorized ? " authorized" : " NOT authorized";
  }
  return s.empty() ? "none" : s;
}

int Participant::remote_writers(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(discovered_mutex_);
  return static_cast<int>(std::count_if(endpoints_.begin(), endpoints_.end(), [&](const auto& e) {
    return e.second.is_writer && e.second.topic == topic;
  }));
}

std::vector<RemoteEndpoint> Participant::endpoints() const {
  std::lock_guard<std::mutex> lock(discovered_mutex_);
  std::vector<RemoteEndpoint> out;
  for (const auto& [guid, e] : endpoints_) {
    out.push_back(e);
    std::ostringstream prefix;
    prefix << guid.guidPrefix;
    const auto it = std::find_if(discovered_.begin(), discovered_.end(),
                                 [&](const auto& d) { return d.first == prefix.str(); });
    if (it != discovered_.end()) out.back().participant = it->second;
  }
  return out;
}

std::vector<RemoteEndpoint> Participant::writers_of(const std::string& topic) const {
  std::vector<RemoteEndpoint> out;
  for (auto& e : endpoints()) {
    if (e.is_writer && e.topic == topic) out.push_back(std::move(e));
  }
  return out;
}

namespace detail {

void WriterListener::on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) {
  counters_->matched = s.current_count;
  if (waker_) waker_->notify();
}
void WriterListener::on_offered_deadline_missed(dds::DataWriter*,
                                                const dds::OfferedDeadlineMissedStatus& s) {
  counters_->deadline_missed += static_cast<std::uint64_t>(s.total_count_change);
  if (waker_) waker_->notify();
}
void WriterListener::on_offered_incompatible_qos(dds::DataWriter*,
                                                 const dds::OfferedIncompatibleQosStatus& s) {
  counters_->incompatible_qos += static_cast<std::uint64_t>(s.total_count_change);
  counters_->last_incompatible_policy = s.last_policy_id;
  if (waker_) waker_->notify();
}
void WriterListener::on_liveliness_lost(dds::DataWriter*, const dds::LivelinessLostStatus& s) {
  counters_->liveliness_lost += static_cast<std::uint64_t>(s.total_count_change);
}

dds::DataWriter* create_writer(Participant& participant, const char* topic_name, dds::TypeSupport type,
                               const std::string& profile, int strength,
                               dds::DataWriterListener* listener) {
  dds::DataWriterQos qos = participant.writer_qos(profile);
  if (strength >= 0) qos.ownership_strength().value = static_cast<std::uint32_t>(strength);
  if (participant.options().netem || !participant.options().shared_memory) qos.data_sharing().off();
  dds::Topic* topic = participant.topic(topic_name, type);
  dds::DataWriter* w =
      participant.publisher()->create_datawriter(topic, qos, listener, dds::StatusMask::all());
  if (!w) {
    throw DdsError(std::string("create_datawriter failed: topic ") + topic_name + ", profile '" +
                   profile + "' (inconsistent QoS in the profile?" +
                   (participant.options().security_dir ? " or the keystore's permissions do not allow "
                                                         "this participant to publish it?)" : ")"));
  }
  return w;
}

dds::DataReader* create_reader(Participant& participant, const char* topic_name, dds::TypeSupport type,
                               const std::string& profile, dds::DataReaderListener* listener,
                               const ReaderFilter& filter) {
  dds::DataReaderQos qos = participant.reader_qos(profile);
  if (participant.options().netem || !participant.options().shared_memory) qos.data_sharing().off();
  dds::TopicDescription* topic = filter.filter_class ? static_cast<dds::TopicDescription*>(
                                                          participant.filtered_topic(topic_name, type, filter))
                                                    : participant.topic(topic_name, type);
  dds::DataReader* r =
      participant.subscriber()->create_datareader(topic, qos, listener, dds::StatusMask::all());
  if (!r) {
    throw DdsError(std::string("create_datareader failed: topic ") + topic_name + ", profile '" +
                   profile + "' (inconsistent QoS in the profile?" +
                   (participant.options().security_dir ? " or the keystore's permissions do not allow "
                                                         "this participant to subscribe to it?)" : ")"));
  }
  return r;
}

std::int64_t arrival_deadline_ns(const Participant& participant, const dds::DataReaderQos& reader_qos,
                                 const std::string& writer_profile) {
  const auto infinite = eprosima::fastrtps::c_TimeInfinite;
  if (reader_qos.deadline().period != infinite) return 0;  // DDS checks it
  eprosima::fastrtps::Duration_t offered = infinite;
  try {
    offered = participant.writer_qos(writer_profile).deadline().period;
  } catch (const ProfileError&) {
    return 0;  // a profiles file for readers only: nothing offered to check against
  }
  if (offered == infinite) return 0;
  return static_cast<std::int64_t>(offered.seconds) * 1'000'000'000 + offered.nanosec;
}

void delete_writer(Participant& participant, dds::DataWriter* w) {
  if (!w) return;
  w->set_listener(nullptr);
  // A reliable writer's last samples may still be unacknowledged (a lost datagram is repaired
  // on the next heartbeat); deleting it at once loses them for good. Seen: a lockstep
  // controller's last status, written just before SIM_SHUTDOWN, never reached the recorder.
  // Bounded, so a matched reader that died costs at most this.
  if (w->get_qos().reliability().kind == dds::RELIABLE_RELIABILITY_QOS) {
    (void)w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 300'000'000));
  }
  const ReturnCode_t rc = participant.publisher()->delete_datawriter(w);
  if (rc != ReturnCode_t::RETCODE_OK) {
    spdlog::error("delete_datawriter failed ({})", rc_name(rc));
  }
}

void delete_reader(Participant& participant, dds::DataReader* r) {
  if (!r) return;
  r->set_listener(nullptr);
  const ReturnCode_t rc = participant.subscriber()->delete_datareader(r);
  if (rc != ReturnCode_t::RETCODE_OK) {
    spdlog::error("delete_datareader failed ({})", rc_name(rc));
  }
}

void on_reader_matched(ReaderCounters* c, const dds::SubscriptionMatchedStatus& s) {
  c->matched = s.current_count;
}

void on_reader_liveliness(ReaderCounters* c, const dds::LivelinessChangedStatus& s) {
  c->alive_writers = s.alive_count;
  if (s.not_alive_count_change > 0) c->liveliness_lost += static_cast<std::uint64_t>(s.not_alive_count_change);
}

}  // namespace detail
}  // namespace skyarm::runtime
