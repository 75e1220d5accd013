/// @file
/// schema_for(): the lookup over the generated table (skyarm_schemas.cpp in the build tree).
#include "common/mcap/schemas.h"

#include <stdexcept>

namespace skyarm::mcap {

const MessageSchema& schema_for(const std::string& type_name) {
  if (const MessageSchema* s = find_schema(type_name)) return *s;
  std::string known;
  for (const auto& s : all_schemas()) known += (known.empty() ? "" : ", ") + s.dds_name;
  throw std::invalid_argument("no MCAP schema for message type '" + type_name + "' (known: " + known + ")");
}

}  // namespace skyarm::mcap
