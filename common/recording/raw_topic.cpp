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

eprosima::fastdds::dds::TypeSupport make_raw_type(const runtime::TopicDescription& topic) {
  // The 4-byte encapsulation header, and headroom: a newer build's type may be larger (fields
  // appended at the end).
  return eprosima::fastdds::dds::TypeSupport(
      new RawPubSubType(topic.type_name, topic.max_serialized_size() + 4 + 4096));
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
  if (own == runtime::profile::kPeriodicReader || own == runtime::profile::kTelemetryReader) {
    return runtime::profile::kRecorderReader;
  }
  return own;
}

}  // namespace skyarm::recording
