#include "common/runtime/decimate_filter.h"

#include <atomic>

#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include "common/config/yaml_reader.h"

namespace skyarm::runtime {
namespace {

namespace dds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

class DecimateFilter : public dds::IContentFilter {
 public:
  explicit DecimateFilter(std::uint32_t every) : every_(every) {}
  /// A writer evaluates with the sample's own sequence number. A reader filtering on arrival
  /// (a writer that does not know this class, or a reader in the writer's process, which Fast DDS
  /// 2.9.1 never filters on the writer) gets no sample identity: it passes every n-th arrival.
  bool evaluate(const SerializedPayload&, const FilterSampleInfo& info, const GUID_t&) const override {
    const auto& sn = info.sample_identity.sequence_number();
    if (sn != eprosima::fastrtps::rtps::SequenceNumber_t::unknown()) {
      return decimate_passes(static_cast<std::uint64_t>(sn.to64long()), every_);
    }
    return decimate_passes(arrivals_.fetch_add(1) + 1, every_);
  }
  void set_every(std::uint32_t every) { every_ = every; }

 private:
  std::uint32_t every_;
  mutable std::atomic<std::uint64_t> arrivals_{0};
};

class DecimateFilterFactory : public dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char*, const char*, const dds::TopicDataType*, const char* expression,
                                     const ParameterSeq&, dds::IContentFilter*& filter) override {
    if (expression == nullptr) {  // only the parameters changed: this filter takes none
      return filter != nullptr ? ReturnCode_t::RETCODE_OK : ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    const std::optional<long long> every = config::parse_integer(expression);
    if (!every || *every < 1 || *every > 1'000'000) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    if (auto* existing = dynamic_cast<DecimateFilter*>(filter)) {
      existing->set_every(static_cast<std::uint32_t>(*every));
    } else {
      filter = new DecimateFilter(static_cast<std::uint32_t>(*every));
    }
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char*, dds::IContentFilter* filter) override {
    delete dynamic_cast<DecimateFilter*>(filter);
    return ReturnCode_t::RETCODE_OK;
  }
};

}  // namespace

bool register_decimate_filter(dds::DomainParticipant* participant) {
  static DecimateFilterFactory factory;
  return participant->register_content_filter_factory(kDecimateFilter, &factory) == ReturnCode_t::RETCODE_OK;
}

std::string decimate_expression(std::uint32_t every) { return std::to_string(every); }

}  // namespace skyarm::runtime
