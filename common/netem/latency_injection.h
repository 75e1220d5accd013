#pragma once
/// @file
/// Turning latency injection on for a process: the participant gets the netem-decorated UDPv4
/// transport and nothing else, so every datagram it sends passes the decorator.
///
/// Typical use in a component (after the XML profile has filled the QoS, before
/// create_participant):
///
///     auto netem = skyarm::netem::select_netem_config(cli_netem);   // --netem / SKYARM_NETEM
///     if (netem) skyarm::netem::apply_latency_injection(qos, *netem, [&](auto& line) { log->info(line); });
///
/// and, for each DataWriter the process creates, apply_latency_injection(writer_qos) (see
/// below: data sharing would bypass every transport).

#include <memory>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "common/netem/netem_config.h"
#include "common/netem/netem_transport.h"

namespace skyarm::netem {

/// Make `qos` use the decorated UDPv4 transport only: `use_builtin_transports = false` (no
/// shared memory, no builtin UDP) and `user_transports` replaced by one NetemTransportDescriptor
/// (other user transports would carry traffic undelayed). Its low level is a copy of the first
/// UDPv4 descriptor already in `user_transports` (e.g. from the `skyarm_participant_udp`
/// profile, so its whitelist and buffer sizes are kept), or a default UDPv4 descriptor. Call it
/// after the profile has filled `qos`, before create_participant.
///
/// Also switches the process-wide intraprocess delivery off (XMLProfileManager::
/// library_settings): participants of one process would otherwise exchange samples without any
/// transport. Installed even when the config shapes nothing, so a 0 ms run uses the same
/// transport as the others. Returns the descriptor (its `counters` report what was done).
/// `log`, if given, receives the start-up description, queue-overflow notices and the
/// shutdown summary.
std::shared_ptr<NetemTransportDescriptor> apply_latency_injection(
    eprosima::fastdds::dds::DomainParticipantQos& qos, const NetemConfig& config, NetemLog log = {});

/// Same, over a caller-made UDPv4 descriptor (interface whitelist, buffer sizes, ports).
std::shared_ptr<NetemTransportDescriptor> apply_latency_injection(
    eprosima::fastdds::dds::DomainParticipantQos& qos, const NetemConfig& config,
    std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor> udp, NetemLog log);

/// Data sharing (Fast DDS 2.9's default AUTO for bounded, unkeyed types) moves samples between
/// processes of one host through shared memory, past every transport: a process with latency
/// injection must switch it off on its writers (a writer without data sharing makes every
/// matched reader use the transport). The reader overload is for completeness.
void apply_latency_injection(eprosima::fastdds::dds::DataWriterQos& qos);
void apply_latency_injection(eprosima::fastdds::dds::DataReaderQos& qos);

}  // namespace skyarm::netem
