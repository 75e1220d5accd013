#include "common/supervision/stall_watch.h"

namespace skyarm::supervision {

std::optional<StallWatch::Duration> StallWatch::top(Duration now) {
  std::optional<Duration> stalled;
  if (have_top_ && now - top_ - wait_ > stall_after_) stalled = now - top_ - wait_;
  have_top_ = true;
  top_ = now;
  wait_ = Duration{0};
  return stalled;
}

}  // namespace skyarm::supervision
