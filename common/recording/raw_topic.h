#pragma once
/// @file
/// Pass-through ("raw") Fast DDS types for recording and playing back SkyArm topics without
/// decoding them: the recorder (components/logger) subscribes with them and `skyarm play`
/// publishes with them.
///
/// Fast DDS 2.9 has no serialized-sample API on DataReader/DataWriter (checked in
/// /usr/include/fastdds/dds/subscriber/DataReader.hpp), so RawPubSubType is a TopicDataType
/// registered under the REAL type name ("skyarm::msg::PlantState", ...) whose deserialize()
/// copies the SerializedPayload bytes (the 4-byte CDR encapsulation header included, exactly as
/// they arrived) into a RawSample, and whose serialize() copies a RawSample's bytes back into
/// the payload. The generated types carry no TypeObject, so endpoints match by type name and a
/// raw endpoint matches the typed ones of every component.
///
/// decode<T>() turns recorded bytes back into the IDL struct (fastcdr, bounds-checked: a short
/// or corrupt buffer returns false, never throws).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/Time_t.h>

#include "common/runtime/topics.h"

namespace skyarm::recording {

/// One sample's serialized payload, encapsulation header included.
struct RawSample {
  std::string bytes;
};

class RawPubSubType : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// `type_name`: the IDL type name; `max_size`: the generated type's maximum serialized size.
  RawPubSubType(const std::string& type_name, std::uint32_t max_size);
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override;
};

/// The reader profile the recorder uses for a topic (see topics.h): realtime periodic,
/// reference and telemetry topics through recorder_reader (deep best-effort history), the
/// command topic through the EXCLUSIVE recorder_command_reader; lockstep topics through their
/// own lossless lockstep profiles (lockstep_recorder_command_reader for commands); status,
/// request and alarm topics through their own reliable transient-local/volatile readers. The
/// bridge reads every topic through the realtime ones: they never slow a writer.
std::string recorder_profile(const runtime::TopicDescription& t, runtime::ClockMode mode);

/// A raw TypeSupport for one of the kAllTopics entries (its max_serialized_size, with headroom).
eprosima::fastdds::dds::TypeSupport make_raw_type(const runtime::TopicDescription& topic);

/// Decodes CDR bytes (encapsulation included) into `out`. False if the bytes are short,
/// malformed, or carry an unknown encapsulation; never throws.
template <class T>
bool decode(const std::string& bytes, T* out) {
  if (bytes.size() < 4 || bytes[0] != 0 || (bytes[1] != 0 && bytes[1] != 1)) return false;
  try {
    eprosima::fastcdr::FastBuffer buffer(const_cast<char*>(bytes.data()), bytes.size());
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    out->deserialize(cdr);
    return true;
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  } catch (const std::exception&) {
    return false;
  }
}

/// Encodes `msg` as CDR (little-endian, encapsulation header included), like a DataWriter.
template <class T>
std::string encode(const T& msg) {
  std::string out(T::getCdrSerializedSize(msg) + 4 + 8, '\0');
  eprosima::fastcdr::FastBuffer buffer(out.data(), out.size());
  eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  cdr.serialize_encapsulation();
  msg.serialize(cdr);
  out.resize(cdr.getSerializedDataLength());
  return out;
}

/// A DDS timestamp (SampleInfo's reception or source time) in ns since the epoch; 0 for an
/// invalid (negative) time. The recorder's and the bridge's log and publish times.
inline std::uint64_t to_ns(const eprosima::fastrtps::rtps::Time_t& t) {
  if (t.seconds() < 0) return 0;
  return static_cast<std::uint64_t>(t.seconds()) * 1000000000ull + t.nanosec();
}

}  // namespace skyarm::recording
