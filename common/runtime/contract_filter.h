#pragma once
/// @file
/// "The active controller's contract, when it changes" as a DDS content filter on
/// skyarm/controller/status (Fast DDS 2.9 custom filter class `SKYARM_CONTRACT`; expression:
/// the refresh period n in [1, 1000000] samples). Every SkyArm participant registers it
/// (runtime::Participant), so a controller evaluates the filter of the monitor's status reader
/// itself, per reader, and sends it only what passes: the active controller's first status,
/// each status whose contract (controller id, epoch, Tc2, Tc3, t0) differs from the last one
/// that passed, and every n-th status of an active controller (by the writer's RTPS sequence
/// number), which repairs a change lost on the way (the topic is best-effort) n samples later.
/// A standby controller's status never passes: the monitor checks only the owner's contract.
///
/// Why: the controller writes its status every control step for the recorders, which need it
/// step by step (rho, the surface norm); the monitor needs only the contract, and receiving a
/// thousand datagrams a second it throws away cost it, and the controller's send path, CPU
/// (bench/RESULTS.md, "Demo CPU"; docs/monitor.md, "Deadline misses", the controllers' status).
///
/// A writer that does not know the class, or a reader in the writer's own process (Fast DDS
/// 2.9.1 never filters on the writer there), leaves the verdict to the reader, which applies
/// the rule on arrival to every writer's statuses together, counting arrivals for the refresh
/// (nothing is lost there for a refresh to repair). A controller that goes active again with
/// an unchanged contract is sent at the next refresh; a takeover re-arms t0, so in practice its
/// first status as the owner is a change (docs/decisions.md, "Takeover re-arms the contract").

#include <cstdint>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>

#include "idl/skyarm.h"

namespace skyarm::runtime {

inline constexpr const char* kContractFilter = "SKYARM_CONTRACT";

/// The filter's rule (also the monitor's own de-duplication, with no refresh): keeps a
/// controller status only when it can change what the monitor knows.
class ContractChanges {
 public:
  /// `refresh_every` > 0: an active controller's status also passes when `sequence_number`
  /// (from 1; 0 = none) is a multiple of it. 0: changes only.
  explicit ContractChanges(std::uint32_t refresh_every = 0) : refresh_every_(refresh_every) {}
  bool operator()(const msg::ControllerStatus& m, std::uint64_t sequence_number = 0);

 private:
  std::uint32_t refresh_every_;
  bool seen_ = false;
  std::uint32_t epoch_ = 0;
  double t0_ = 0, tc2_ = 0, tc3_ = 0;
  eprosima::fastrtps::fixed_string<64> id_;
};

/// Registers the filter class with `participant` (once per participant; the factory is static).
/// False if Fast DDS refused it.
bool register_contract_filter(eprosima::fastdds::dds::DomainParticipant* participant);

/// The expression for "changes, and every `refresh_every`-th status".
std::string contract_expression(std::uint32_t refresh_every);

}  // namespace skyarm::runtime
