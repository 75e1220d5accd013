#include "common/runtime/contract_filter.h"

#include <exception>
#include <map>
#include <mutex>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include "common/runtime/filter_factory.h"
#include "common/runtime/topics.h"

namespace skyarm::runtime {

bool ContractChanges::operator()(const msg::ControllerStatus& m, std::uint64_t sequence_number) {
  if (!m.active()) return false;
  const auto& h = m.header();
  const bool same = seen_ && h.epoch() == epoch_ && m.t0() == t0_ && m.tc2() == tc2_ && m.tc3() == tc3_ &&
                    m.controller_id() == id_;
  const bool refresh = refresh_every_ > 0 && sequence_number != 0 && sequence_number % refresh_every_ == 0;
  if (same && !refresh) return false;
  seen_ = true;
  epoch_ = h.epoch();
  t0_ = m.t0();
  tc2_ = m.tc2();
  tc3_ = m.tc3();
  id_ = m.controller_id();
  return true;
}

namespace {

namespace dds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

class ContractFilter final : public dds::IContentFilter {
 public:
  explicit ContractFilter(std::uint32_t refresh_every) : refresh_every_(refresh_every) {}

  /// Fast DDS makes one filter per remote reader on a writer, but one per filtered topic on the
  /// reader side, shared by that topic's readers and called from their receive paths: hence a
  /// rule per reader GUID, and a lock (uncontended on the writer, which calls it under its own).
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo& info, const GUID_t& reader) const override {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      // Reads the payload without touching it (the type support's deserialize() would write
      // its encapsulation field, and on a writer this is the writer's own change).
      eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload.data), payload.length);
      eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
      cdr.read_encapsulation();
      scratch_.deserialize(cdr);
    } catch (const std::exception&) {
      return true;  // not ours to judge: the reader's own checks reject a malformed sample
    }
    auto it = readers_.find(reader);
    if (it == readers_.end()) it = readers_.emplace(reader, PerReader{ContractChanges(refresh_every_)}).first;
    return it->second.rule(scratch_, detail::sample_number(info, &it->second.arrivals));
  }

  void reset(std::uint32_t refresh_every) {
    std::lock_guard<std::mutex> lock(mutex_);
    refresh_every_ = refresh_every;
    readers_.clear();
  }

 private:
  struct PerReader {
    ContractChanges rule;
    std::uint64_t arrivals = 0;
  };
  mutable std::mutex mutex_;
  std::uint32_t refresh_every_;
  mutable std::map<GUID_t, PerReader> readers_;
  mutable msg::ControllerStatus scratch_;  // reused for every sample
};

}  // namespace

bool register_contract_filter(dds::DomainParticipant* participant) {
  static detail::IntegerFilterFactory<ContractFilter> factory(Topic<msg::ControllerStatus>::kTypeName);
  return participant->register_content_filter_factory(kContractFilter, &factory) == ReturnCode_t::RETCODE_OK;
}

std::string contract_expression(std::uint32_t refresh_every) { return std::to_string(refresh_every); }

}  // namespace skyarm::runtime
