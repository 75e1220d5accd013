#include "common/runtime/topics.h"

namespace skyarm::runtime {

const char* to_string(ClockMode mode) {
  return mode == ClockMode::kLockstep ? "lockstep" : "realtime";
}

}  // namespace skyarm::runtime
