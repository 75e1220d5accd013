#include "common/runtime/contract_filter.h"

#include <cstring>
#include <exception>
#include <optional>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include "common/config/yaml_reader.h"
#include "common/runtime/topics.h"

namespace skyarm::runtime {

bool ContractChanges::operator()(const msg::ControllerStatus& m, std::uint64_t sequence_number) {
  if (!m.active()) return false;
  const auto& h = m.header();
  const bool same = seen_ && h.epoch() == epoch_ && m.t0() == t0_ && m.tc2() == tc2_ && m.tc3() == tc3_ &&
                    m.controller_id() == id_;
  if (same && !(refresh_every_ > 0 && sequence_number % refresh_every_ == 0)) return false;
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
  explicit ContractFilter(std::uint32_t refresh_every) : rule_(refresh_every) {}

  /// One instance per filtered reader (Fast DDS creates one per remote reader on the writer),
  /// called by one thread at a time: the writer's, under its lock, or the reader's receive path.
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo& info, const GUID_t&) const override {
    try {
      // Reads the payload without touching it (the type support's deserialize() would write
      // its encapsulation field, and this is the writer's own change).
      eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload.data), payload.length);
      eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
      cdr.read_encapsulation();
      scratch_.deserialize(cdr);
    } catch (const std::exception&) {
      return true;  // not ours to judge: the reader's own checks reject a malformed sample
    }
    const auto& sn = info.sample_identity.sequence_number();
    const std::uint64_t n = sn != eprosima::fastrtps::rtps::SequenceNumber_t::unknown()
                                ? static_cast<std::uint64_t>(sn.to64long())
                                : ++arrivals_;
    return rule_(scratch_, n);
  }

 private:
  mutable ContractChanges rule_;
  mutable msg::ControllerStatus scratch_;  // reused: no allocation once warm
  mutable std::uint64_t arrivals_ = 0;
};

class ContractFilterFactory : public dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char*, const char* type_name, const dds::TopicDataType*,
                                     const char* expression, const ParameterSeq&,
                                     dds::IContentFilter*& filter) override {
    if (expression == nullptr) {  // only the parameters changed: this filter takes none
      return filter != nullptr ? ReturnCode_t::RETCODE_OK : ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    if (type_name == nullptr || std::strcmp(type_name, Topic<msg::ControllerStatus>::kTypeName) != 0) {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;  // a filter of controller statuses only
    }
    const std::optional<long long> every = config::parse_integer(expression);
    if (!every || *every < 1 || *every > 1'000'000) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    delete dynamic_cast<ContractFilter*>(filter);  // a new expression: start from scratch
    filter = new ContractFilter(static_cast<std::uint32_t>(*every));
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char*, dds::IContentFilter* filter) override {
    delete dynamic_cast<ContractFilter*>(filter);
    return ReturnCode_t::RETCODE_OK;
  }
};

}  // namespace

bool register_contract_filter(dds::DomainParticipant* participant) {
  static ContractFilterFactory factory;
  return participant->register_content_filter_factory(kContractFilter, &factory) == ReturnCode_t::RETCODE_OK;
}

std::string contract_expression(std::uint32_t refresh_every) { return std::to_string(refresh_every); }

}  // namespace skyarm::runtime
