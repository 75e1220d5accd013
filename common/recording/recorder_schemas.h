#pragma once
/// @file
/// The MCAP schema record the recorder writes for each SkyArm topic: the type's ROS 2 msg
/// definition (encoding "ros2msg", CDR messages), which Foxglove/Lichtblick and PlotJuggler
/// decode. The definitions are generated from idl/skyarm.idl at build
/// time (common/mcap); this file only picks the one for a topic.

#include <string>

#include "common/runtime/topics.h"

namespace skyarm::recording {

struct RecorderSchema {
  std::string name;      ///< e.g. "skyarm/msg/PlantState"
  std::string encoding;  ///< "ros2msg"
  std::string data;      ///< the definition text (with its dependencies, ROS 2 style)
};

/// Throws std::logic_error if the build has no schema for the topic's type.
RecorderSchema recorder_schema(const runtime::TopicDescription& topic);

}  // namespace skyarm::recording
