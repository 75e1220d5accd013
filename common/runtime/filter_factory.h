#pragma once
/// @file
/// What SkyArm's custom DDS content filter classes share (decimate_filter.h, contract_filter.h):
/// an expression that is one integer in [1, 1 000 000], a factory that updates a filter in place
/// when its expression changes, and the sample's number, the writer's RTPS sequence number where
/// Fast DDS gives it (writer-side evaluation), else the count of arrivals.
/// Internal to common/runtime.

#include <cstdint>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>

#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include "common/config/yaml_reader.h"

namespace skyarm::runtime::detail {

/// The writer's sequence number of the sample being evaluated, or `++*arrivals` when Fast DDS
/// 2.9.1 gives none (evaluation on arrival at the reader).
template <class Counter>
std::uint64_t sample_number(const eprosima::fastdds::dds::IContentFilter::FilterSampleInfo& info, Counter* arrivals) {
  const auto& sn = info.sample_identity.sequence_number();
  if (sn != eprosima::fastrtps::rtps::SequenceNumber_t::unknown()) return static_cast<std::uint64_t>(sn.to64long());
  return ++*arrivals;
}

/// A factory of `Filter`s, each made from one integer (`Filter(n)`, `Filter::reset(n)`).
/// `type_name` non-null: the class filters that type only.
template <class Filter>
class IntegerFilterFactory : public eprosima::fastdds::dds::IContentFilterFactory {
 public:
  explicit IntegerFilterFactory(const char* type_name = nullptr) : type_name_(type_name) {}

  ReturnCode_t create_content_filter(const char*, const char* type_name, const eprosima::fastdds::dds::TopicDataType*,
                                     const char* expression, const ParameterSeq&,
                                     eprosima::fastdds::dds::IContentFilter*& filter) override {
    if (expression == nullptr) {  // only the parameters changed: these filters take none
      return filter != nullptr ? ReturnCode_t::RETCODE_OK : ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    if (type_name_ != nullptr && (type_name == nullptr || std::strcmp(type_name, type_name_) != 0)) {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    const std::optional<long long> n = config::parse_integer(expression);
    if (!n || *n < 1 || *n > 1'000'000) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    if (auto* existing = dynamic_cast<Filter*>(filter)) {
      existing->reset(static_cast<std::uint32_t>(*n));  // in place: it may be in use
    } else {
      filter = new Filter(static_cast<std::uint32_t>(*n));
    }
    return ReturnCode_t::RETCODE_OK;
  }

  /// Frees a filter only after kRetired newer ones were retired: Fast DDS 2.9.1 changes a
  /// writer's per-reader filters when a reader unmatches outside the writer's lock, so the
  /// writer's thread may still be evaluating the filter it is told to delete.
  ReturnCode_t delete_content_filter(const char*, eprosima::fastdds::dds::IContentFilter* filter) override {
    auto* f = dynamic_cast<Filter*>(filter);
    if (f == nullptr) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    std::lock_guard<std::mutex> lock(mutex_);
    retired_.emplace_back(f);
    if (retired_.size() > kRetired) retired_.pop_front();
    return ReturnCode_t::RETCODE_OK;
  }

 private:
  static constexpr std::size_t kRetired = 16;
  const char* type_name_;
  std::mutex mutex_;
  std::deque<std::unique_ptr<Filter>> retired_;
};

}  // namespace skyarm::runtime::detail
