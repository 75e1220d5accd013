#pragma once
/// @file
/// The MCAP schemas of every SkyArm message type (library skyarm_mcap_schemas): ROS 2 message
/// definitions ("ros2msg" schema encoding; messages are "cdr", the bytes Fast DDS puts on the
/// wire, 4-byte encapsulation header included), generated at build time from idl/skyarm.idl by
/// tools/mcap/idl_to_ros2msg.py, so a recording's schemas always match the IDL it was built
/// with. Foxglove/Lichtblick and PlotJuggler decode them. No Fast DDS needed.
///
/// Usage (the recorder):
///   const auto& s = skyarm::mcap::schema_for("skyarm::msg::PlantState");  // or the DDS type
///   auto schema_id = writer.add_schema(s.name, s.encoding, s.data);      // name of a TopicDataType
///   auto channel_id = writer.add_channel(schema_id, "skyarm/plant/state", "cdr", {...});

#include <string>
#include <vector>

namespace skyarm::mcap {

struct MessageSchema {
  std::string dds_name;   ///< the IDL/Fast DDS type name, e.g. "skyarm::msg::PlantState"
  std::string name;       ///< the MCAP schema name, e.g. "skyarm/msg/PlantState"
  std::string encoding;   ///< "ros2msg"
  std::string data;       ///< the definition, nested types appended ("====...\nMSG: skyarm/X")
};

/// Every struct of idl/skyarm.idl (SampleHeader included), in IDL order.
const std::vector<MessageSchema>& all_schemas();

/// The schema of `type_name`, given as the DDS name ("skyarm::msg::PlantState"), the MCAP
/// name ("skyarm/msg/PlantState") or the bare name ("PlantState"); nullptr if it is not a
/// SkyArm type.
inline const MessageSchema* find_schema(const std::string& type_name) {
  for (const auto& s : all_schemas()) {
    if (s.dds_name == type_name || s.name == type_name ||
        s.dds_name.compare(s.dds_name.rfind(':') + 1, std::string::npos, type_name) == 0) {
      return &s;
    }
  }
  return nullptr;
}

/// Like find_schema(), but throws std::invalid_argument naming the type if it is unknown.
const MessageSchema& schema_for(const std::string& type_name);

}  // namespace skyarm::mcap
