#include "common/recording/recorder_schemas.h"

#include <stdexcept>

#include "common/mcap/schemas.h"

namespace skyarm::recording {

RecorderSchema recorder_schema(const runtime::TopicDescription& topic) {
  const mcap::MessageSchema* s = mcap::find_schema(topic.type_name);
  if (!s) throw std::logic_error(std::string("no MCAP schema for ") + topic.type_name + " (topic " + topic.name + ")");
  return {s->name, s->encoding, s->data};
}

}  // namespace skyarm::recording
