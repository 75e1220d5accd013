#include "common/runtime/topics.h"

namespace skyarm::runtime {

const char* to_string(ClockMode mode) {
  return mode == ClockMode::kLockstep ? "lockstep" : "realtime";
}

const TopicDescription* find_topic(const std::string& name) {
  for (const auto& t : kAllTopics) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

}  // namespace skyarm::runtime
