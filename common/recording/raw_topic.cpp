#include "common/recording/raw_topic.h"

#include <cstring>

namespace skyarm::recording {

using eprosima::fastrtps::rtps::SerializedPayload_t;

RawPubSubType::RawPubSubType(const std::string& type_name, std::uint32_t max_size) {
  setName(type_name.c_str());
  m_typeSize = max_size;
  m_isGetKeyDefined = false;
  // The generated types register no TypeObject either: match by name only.
  auto_fill_type_object(false);
  auto_fill_type_information(false);
}

bool RawPubSubType::serialize(void* data, SerializedPayload_t* payload) {
  const RawSample* s = static_cast<const RawSample*>(data);
  if (s->bytes.size() < 4 || s->bytes.size() > payload->max_size) return false;
  std::memcpy(payload->data, s->bytes.data(), s->bytes.size());
  payload->length = static_cast<std::uint32_t>(s->bytes.size());
  // Byte 1 of the encapsulation: 0 = CDR_BE, 1 = CDR_LE.
  payload->encapsulation = s->bytes[1] == 1 ? CDR_LE : CDR_BE;
  return true;
}

bool RawPubSubType::deserialize(SerializedPayload_t* payload, void* data) {
  RawSample* s = static_cast<RawSample*>(data);
  s->bytes.assign(reinterpret_cast<const char*>(payload->data), payload->length);
  return true;
}

std::function<std::uint32_t()> RawPubSubType::getSerializedSizeProvider(void* data) {
  return [data]() -> std::uint32_t { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
}

void* RawPubSubType::createData() { return new RawSample(); }
void RawPubSubType::deleteData(void* data) { delete static_cast<RawSample*>(data); }

bool RawPubSubType::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) { return false; }

namespace {
template <class T>
std::uint32_t max_size_of() {
  typename runtime::Topic<T>::PubSubType t;
  return t.m_typeSize;
}

std::uint32_t max_size(const std::string& topic) {
  using namespace runtime;
  if (topic == Topic<msg::PlantState>::kName) return max_size_of<msg::PlantState>();
  if (topic == Topic<msg::PlantTruth>::kName) return max_size_of<msg::PlantTruth>();
  if (topic == Topic<msg::PlantStatus>::kName) return max_size_of<msg::PlantStatus>();
  if (topic == Topic<msg::Reference>::kName) return max_size_of<msg::Reference>();
  if (topic == Topic<msg::DisturbanceEstimate>::kName) return max_size_of<msg::DisturbanceEstimate>();
  if (topic == Topic<msg::ObserverStatus>::kName) return max_size_of<msg::ObserverStatus>();
  if (topic == Topic<msg::ControlCommand>::kName) return max_size_of<msg::ControlCommand>();
  if (topic == Topic<msg::ControllerStatus>::kName) return max_size_of<msg::ControllerStatus>();
  if (topic == Topic<msg::SimControl>::kName) return max_size_of<msg::SimControl>();
  if (topic == Topic<msg::SwitchRequest>::kName) return max_size_of<msg::SwitchRequest>();
  if (topic == Topic<msg::MonitorAlarm>::kName) return max_size_of<msg::MonitorAlarm>();
  if (topic == Topic<msg::EffectiveConfig>::kName) return max_size_of<msg::EffectiveConfig>();
  return 64 * 1024;
}
}  // namespace

const runtime::TopicDescription* find_topic(const std::string& name) {
  for (const auto& t : runtime::kAllTopics) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

eprosima::fastdds::dds::TypeSupport make_raw_type(const runtime::TopicDescription& topic) {
  // Headroom: a newer build's type may be larger (fields appended at the end).
  return eprosima::fastdds::dds::TypeSupport(new RawPubSubType(topic.type_name, max_size(topic.name) + 4096));
}

/// The reader profile the recorder uses for a topic (see topics.h): realtime periodic,
/// reference and telemetry topics through recorder_reader (deep best-effort history), the
/// command topic through the EXCLUSIVE recorder_command_reader; lockstep topics through their
/// own lossless lockstep profiles (lockstep_recorder_command_reader for commands); status,
/// request and alarm topics through their own reliable transient-local/volatile readers.
std::string recorder_profile(const runtime::TopicDescription& t, runtime::ClockMode mode) {
  const std::string own = mode == runtime::ClockMode::kLockstep ? t.lockstep_reader : t.realtime_reader;
  if (own == runtime::profile::kCommandReader) return runtime::profile::kRecorderCommandReader;
  if (own == runtime::profile::kLockstepCommandReader) return runtime::profile::kLockstepRecorderCommandReader;
  if (own == runtime::profile::kPeriodicReader || own == runtime::profile::kReferenceReader ||
      own == runtime::profile::kTelemetryReader) {
    return runtime::profile::kRecorderReader;
  }
  return own;
}

}  // namespace skyarm::recording
