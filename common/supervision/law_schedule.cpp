#include "common/supervision/law_schedule.h"

namespace skyarm::supervision {

LawSchedule::Step LawSchedule::on_state(std::uint64_t k, std::uint32_t epoch, bool strongest) {
  Step s;
  if (!shadow_) {
    // The standby starts its law fresh (re-armed) when it becomes the strongest live controller.
    if (strongest && !running_) {
      armed_ = false;
      s.started = true;
    } else if (!strongest && running_) {
      s.stopped = true;
    }
    running_ = strongest;
  }
  if (!running_) {
    last_k_ = k;
    return s;  // kIdle
  }
  s.h = period_;
  if (!armed_ || epoch != epoch_) {
    epoch_ = epoch;
    armed_ = true;
    resync_ = false;
    s.action = Action::kArm;
  } else if (resync_ && k > last_k_) {
    resync_ = false;
    s.action = Action::kStep;
  } else if (k > last_k_) {
    s.action = Action::kStep;
    s.h = static_cast<double>(k - last_k_) * period_;
  } else {
    s.action = Action::kResend;
    s.same = k == last_k_;
    return s;
  }
  last_k_ = k;
  return s;
}

}  // namespace skyarm::supervision
