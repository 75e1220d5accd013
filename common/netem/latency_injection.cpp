#include "common/netem/latency_injection.h"

#include <fastrtps/xmlparser/XMLProfileManager.h>

namespace skyarm::netem {

std::shared_ptr<NetemTransportDescriptor> apply_latency_injection(
    eprosima::fastdds::dds::DomainParticipantQos& qos, const NetemConfig& config, NetemLog log) {
  // Keep the settings of a UDPv4 descriptor the profile already configured (a copy: the
  // profile's descriptor object stays untouched for other participants).
  std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor> udp;
  for (const auto& transport : qos.transport().user_transports) {
    if (auto existing = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(transport)) {
      udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(*existing);
      break;
    }
  }
  if (!udp) udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  return apply_latency_injection(qos, config, std::move(udp), std::move(log));
}

std::shared_ptr<NetemTransportDescriptor> apply_latency_injection(
    eprosima::fastdds::dds::DomainParticipantQos& qos, const NetemConfig& config,
    std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor> udp, NetemLog log) {
  auto descriptor = std::make_shared<NetemTransportDescriptor>(std::move(udp), config, std::move(log));
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  qos.transport().user_transports.push_back(descriptor);

  eprosima::fastrtps::LibrarySettingsAttributes library = eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings();
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  return descriptor;
}

void apply_latency_injection(eprosima::fastdds::dds::DataWriterQos& qos) { qos.data_sharing().off(); }

void apply_latency_injection(eprosima::fastdds::dds::DataReaderQos& qos) { qos.data_sharing().off(); }

}  // namespace skyarm::netem
