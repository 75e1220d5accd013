#pragma once
/// @file
/// Every SkyArm topic: its name, its IDL type and the QoS profile names (in
/// deploy/qos/skyarm_profiles.xml) its writers and readers use in each clock mode.
///
/// QoS is data: code names a profile, the XML file says what it means. The only QoS a process
/// sets in code is its command writer's OWNERSHIP_STRENGTH (a per-controller option).
///
/// | topic                        | type                | realtime profile        | lockstep profile |
/// | ---------------------------- | ------------------- | ----------------------- | ---------------- |
/// | skyarm/plant/state           | PlantState          | periodic                | lockstep         |
/// | skyarm/plant/truth           | PlantTruth          | telemetry               | lockstep         |
/// | skyarm/plant/status          | PlantStatus         | status                  | status           |
/// | skyarm/reference/trajectory  | ReferenceSegment    | status                  | status           |
/// | skyarm/observer/estimate     | DisturbanceEstimate | periodic                | lockstep         |
/// | skyarm/observer/status       | ObserverStatus      | status                  | status           |
/// | skyarm/controller/command    | ControlCommand      | command (EXCLUSIVE)     | lockstep_command |
/// | skyarm/controller/status     | ControllerStatus    | telemetry               | lockstep         |
/// | skyarm/sim/control           | SimControl          | status                  | status           |
/// | skyarm/controller/switch     | SwitchRequest       | request                 | request          |
/// | skyarm/monitor/alarm         | MonitorAlarm        | alarm                   | alarm            |
/// | skyarm/config/effective      | EffectiveConfig     | config                  | config           |
///
/// Profile names are `<profile>_writer` / `<profile>_reader`. A recorder (the logger, `skyarm
/// topic echo`) that must see every sample of a periodic topic uses `recorder_reader`
/// (`recorder_command_reader` for the command topic) in realtime: best-effort, deep history, no
/// deadline, so it never slows or fails a writer. Lockstep readers are already lossless
/// (`lockstep_recorder_command_reader` for commands).

#include <cstdint>
#include <string>

#include "idl/skyarm.h"
#include "idl/skyarmPubSubTypes.h"

namespace skyarm::runtime {

/// How the loop is clocked (docs/architecture.md, "Modes").
enum class ClockMode {
  kRealtime,  ///< plant on an absolute-deadline wall-clock timer; others react to samples
  kLockstep,  ///< plant publishes state k and waits for the command computed from state k
};

/// "realtime" / "lockstep".
const char* to_string(ClockMode mode);

namespace topic {
inline constexpr const char* kPlantState = "skyarm/plant/state";
inline constexpr const char* kPlantTruth = "skyarm/plant/truth";
inline constexpr const char* kPlantStatus = "skyarm/plant/status";
inline constexpr const char* kReference = "skyarm/reference/trajectory";
inline constexpr const char* kEstimate = "skyarm/observer/estimate";
inline constexpr const char* kObserverStatus = "skyarm/observer/status";
inline constexpr const char* kCommand = "skyarm/controller/command";
inline constexpr const char* kControllerStatus = "skyarm/controller/status";
inline constexpr const char* kSimControl = "skyarm/sim/control";
inline constexpr const char* kSwitch = "skyarm/controller/switch";
inline constexpr const char* kMonitorAlarm = "skyarm/monitor/alarm";
inline constexpr const char* kConfig = "skyarm/config/effective";
}  // namespace topic

namespace profile {
// Participant profiles.
/// Default transports (shared memory + UDPv4): one host.
inline constexpr const char* kParticipant = "skyarm_participant";
/// UDPv4 only: containers, network namespaces, latency injection (no shared memory).
inline constexpr const char* kParticipantUdp = "skyarm_participant_udp";
/// UDPv4 only with 4 MiB receive buffers: the recorders (logger, monitor, bridge).
inline constexpr const char* kParticipantRecorder = "skyarm_participant_recorder";

// Realtime endpoint profiles.
/// Best-effort, keep-last 1, DEADLINE 5 ms (5 periods of 1 kHz): state, estimate.
inline constexpr const char* kPeriodicWriter = "periodic_writer";
inline constexpr const char* kPeriodicReader = "periodic_reader";
/// periodic + EXCLUSIVE ownership; the readers request the DEADLINE (reader KEEP_LAST 1).
inline constexpr const char* kCommandWriter = "command_writer";
inline constexpr const char* kCommandReader = "command_reader";
/// Reliable, keep-last 8, transient-local, 10 ms heartbeat: status, sim control and the
/// reference's trajectory segments (sent when the plan changes, read by late joiners too).
inline constexpr const char* kStatusWriter = "status_writer";
inline constexpr const char* kStatusReader = "status_reader";
/// Best-effort, keep-last 1, no deadline: per-step telemetry, read by the monitor and the
/// recorders but not by the loop: the controller's status (published every control step so a
/// recorder can rebuild rho and the surface norm step by step) and the plant's truth. No
/// offered DEADLINE: Fast DDS 2.9.1 restarts a timer on the event thread for every sample such
/// a writer writes, and the monitor checks these topics' arrival on its own clock anyway
/// (docs/architecture.md, "Deadlines").
inline constexpr const char* kTelemetryWriter = "telemetry_writer";
inline constexpr const char* kTelemetryReader = "telemetry_reader";
/// Reliable, VOLATILE, keep-last 16, 10 ms heartbeat: run-time requests (controller switch) that
/// a process started later must not see.
inline constexpr const char* kRequestWriter = "request_writer";
inline constexpr const char* kRequestReader = "request_reader";
/// Reliable, TRANSIENT_LOCAL, keep-last 64, 10 ms heartbeat: monitor alarms (a late joiner
/// still gets the recent ones).
inline constexpr const char* kAlarmWriter = "alarm_writer";
inline constexpr const char* kAlarmReader = "alarm_reader";
/// Reliable, TRANSIENT_LOCAL; writer keep-last 16 (play multiplexes), reader 64: each process's
/// effective configuration, written once (common/runtime/config_consensus.h).
inline constexpr const char* kConfigWriter = "config_writer";
inline constexpr const char* kConfigReader = "config_reader";
/// Best-effort, keep-last 1000, no deadline: sees every sample of a periodic topic.
inline constexpr const char* kRecorderReader = "recorder_reader";
/// recorder_reader + EXCLUSIVE ownership (ownership kinds must match): the owner's commands.
inline constexpr const char* kRecorderCommandReader = "recorder_command_reader";

// Lockstep endpoint profiles: reliable, KEEP_ALL (bounded), transient-local, 5 ms heartbeat,
// no deadline and no liveliness lease (a lockstep step has no wall-clock period).
// KEEP_ALL blocks write() while a reliable reader has not acknowledged a full history: in
// lockstep that back-pressure is wanted, it is what makes the run lossless.
inline constexpr const char* kLockstepWriter = "lockstep_writer";
inline constexpr const char* kLockstepReader = "lockstep_reader";
/// lockstep + EXCLUSIVE ownership (so hot-swap setups match in both modes).
inline constexpr const char* kLockstepCommandWriter = "lockstep_command_writer";
inline constexpr const char* kLockstepCommandReader = "lockstep_command_reader";
/// lockstep_command_reader with KEEP_ALL: a recorder of every command in lockstep (the plant's
/// own reader is KEEP_LAST 1, upstream #5182).
inline constexpr const char* kLockstepRecorderCommandReader = "lockstep_recorder_command_reader";
}  // namespace profile

/// Compile-time description of a topic: name, IDL type, TopicDataType and profile base names.
/// `Topic<msg::PlantState>::kName` etc. Each message type is published on exactly one topic.
template <class T>
struct Topic;

#define SKYARM_TOPIC(Type, topic_name, rt_profile, ls_profile)                 \
  template <>                                                                  \
  struct Topic<msg::Type> {                                                    \
    using Message = msg::Type;                                                 \
    using PubSubType = msg::Type##PubSubType;                                  \
    static constexpr const char* kName = topic_name;                           \
    static constexpr const char* kTypeName = "skyarm::msg::" #Type;            \
    static constexpr const char* kRealtimeWriter = rt_profile "_writer";       \
    static constexpr const char* kRealtimeReader = rt_profile "_reader";       \
    static constexpr const char* kLockstepWriter = ls_profile "_writer";       \
    static constexpr const char* kLockstepReader = ls_profile "_reader";       \
    static const char* writer_profile(ClockMode m) {                           \
      return m == ClockMode::kLockstep ? kLockstepWriter : kRealtimeWriter;    \
    }                                                                          \
    static const char* reader_profile(ClockMode m) {                           \
      return m == ClockMode::kLockstep ? kLockstepReader : kRealtimeReader;    \
    }                                                                          \
  }

SKYARM_TOPIC(PlantState, "skyarm/plant/state", "periodic", "lockstep");
SKYARM_TOPIC(PlantTruth, "skyarm/plant/truth", "telemetry", "lockstep");
SKYARM_TOPIC(PlantStatus, "skyarm/plant/status", "status", "status");
SKYARM_TOPIC(ReferenceSegment, "skyarm/reference/trajectory", "status", "status");
SKYARM_TOPIC(DisturbanceEstimate, "skyarm/observer/estimate", "periodic", "lockstep");
SKYARM_TOPIC(ObserverStatus, "skyarm/observer/status", "status", "status");
SKYARM_TOPIC(ControlCommand, "skyarm/controller/command", "command", "lockstep_command");
SKYARM_TOPIC(ControllerStatus, "skyarm/controller/status", "telemetry", "lockstep");
SKYARM_TOPIC(SimControl, "skyarm/sim/control", "status", "status");
SKYARM_TOPIC(SwitchRequest, "skyarm/controller/switch", "request", "request");
SKYARM_TOPIC(MonitorAlarm, "skyarm/monitor/alarm", "alarm", "alarm");
SKYARM_TOPIC(EffectiveConfig, "skyarm/config/effective", "config", "config");

#undef SKYARM_TOPIC

/// Name, type name, profiles and size bound of every topic, for the tools that handle any
/// topic by name (`skyarm topic`, the recorder, the bridge) and for docs.
struct TopicDescription {
  const char* name;
  const char* type_name;
  const char* realtime_writer;
  const char* realtime_reader;
  const char* lockstep_writer;
  const char* lockstep_reader;
  /// The largest serialized sample of the type (bytes), as its generated code bounds it.
  std::uint32_t (*max_serialized_size)();
};

namespace detail {
template <class T>
std::uint32_t max_serialized_size() {
  return static_cast<std::uint32_t>(T::getMaxCdrSerializedSize());
}
}  // namespace detail

template <class T>
constexpr TopicDescription describe() {
  using Tp = Topic<T>;
  return {Tp::kName,           Tp::kTypeName,       Tp::kRealtimeWriter,
          Tp::kRealtimeReader, Tp::kLockstepWriter, Tp::kLockstepReader,
          &detail::max_serialized_size<T>};
}

inline constexpr TopicDescription kAllTopics[] = {
    describe<msg::PlantState>(),          describe<msg::PlantTruth>(),
    describe<msg::PlantStatus>(),         describe<msg::ReferenceSegment>(),
    describe<msg::DisturbanceEstimate>(), describe<msg::ObserverStatus>(),
    describe<msg::ControlCommand>(),      describe<msg::ControllerStatus>(),
    describe<msg::SimControl>(),          describe<msg::SwitchRequest>(),
    describe<msg::MonitorAlarm>(),        describe<msg::EffectiveConfig>(),
};

/// The description of the topic called `name`, or nullptr if it is not a SkyArm topic.
const TopicDescription* find_topic(const std::string& name);

}  // namespace skyarm::runtime
