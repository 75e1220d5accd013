#pragma once
/// @file
/// "Every n-th sample" as a DDS content filter (Fast DDS 2.9 custom filter class
/// `SKYARM_DECIMATE`, expression: n in [1, 1000000]): a sample passes when its writer's RTPS
/// sequence number is a multiple of n. Every SkyArm participant registers it
/// (runtime::Participant), so a writer evaluates the filter of a remote reader itself and sends
/// it only what passes; a writer that does not know the class sends everything and the reader
/// filters on arrival, with the same verdict (the sequence number is the writer's).
///
/// What uses it: the bridge reads the loop's per-step topics at `bridge.relay_rate`
/// (docs/bridge.md, "Cost"). Fast DDS filters on the writer only for a writer with an infinite
/// liveliness lease, which every SkyArm writer has; a reader in the writer's own process drops
/// what does not pass on arrival.

#include <cstdint>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>

namespace skyarm::runtime {

inline constexpr const char* kDecimateFilter = "SKYARM_DECIMATE";

/// Registers the filter class with `participant` (once per participant; the factory is static).
/// False if Fast DDS refused it.
bool register_decimate_filter(eprosima::fastdds::dds::DomainParticipant* participant);

/// The expression for "every n-th sample".
std::string decimate_expression(std::uint32_t every);

/// The filter's verdict for a writer's sequence number (the one rule, also for tests).
inline bool decimate_passes(std::uint64_t sequence_number, std::uint32_t every) {
  return every <= 1 || sequence_number % every == 0;
}

}  // namespace skyarm::runtime
