#include "common/runtime/decimate_filter.h"

#include <atomic>

#include "common/runtime/filter_factory.h"

namespace skyarm::runtime {
namespace {

namespace dds = eprosima::fastdds::dds;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

class DecimateFilter final : public dds::IContentFilter {
 public:
  explicit DecimateFilter(std::uint32_t every) : every_(every) {}
  /// A writer evaluates with the sample's own sequence number. A reader filtering on arrival
  /// (a writer that does not know this class, or a reader in the writer's process, which Fast DDS
  /// 2.9.1 never filters on the writer) gets no sample identity: it passes every n-th arrival.
  bool evaluate(const SerializedPayload&, const FilterSampleInfo& info, const GUID_t&) const override {
    return decimate_passes(detail::sample_number(info, &arrivals_), every_.load());
  }
  void reset(std::uint32_t every) { every_ = every; }

 private:
  std::atomic<std::uint32_t> every_;
  mutable std::atomic<std::uint64_t> arrivals_{0};
};

}  // namespace

bool register_decimate_filter(dds::DomainParticipant* participant) {
  static detail::IntegerFilterFactory<DecimateFilter> factory;
  return participant->register_content_filter_factory(kDecimateFilter, &factory) == ReturnCode_t::RETCODE_OK;
}

std::string decimate_expression(std::uint32_t every) { return std::to_string(every); }

}  // namespace skyarm::runtime
