#include "common/supervision/owner_follow.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "common/supervision/failover_policy.h"

namespace skyarm::supervision {

namespace {
std::int64_t default_retry(std::int64_t silence_ns) {
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  if (silence_ns >= kMax / 10) return kMax;
  return std::max(OwnerFollow::kRetryNs, 10 * silence_ns);
}
}  // namespace

OwnerFollow::OwnerFollow(std::int64_t silence_ns) : OwnerFollow(silence_ns, default_retry(silence_ns)) {}

OwnerFollow::OwnerFollow(std::int64_t silence_ns, std::int64_t retry_ns) : silence_ns_(silence_ns), retry_ns_(retry_ns) {
  if (!(silence_ns > 0 && silence_ns < retry_ns)) {
    throw std::invalid_argument("OwnerFollow: need 0 < silence < retry (got " + std::to_string(silence_ns) + " ns, " +
                                std::to_string(retry_ns) + " ns)");
  }
}

void OwnerFollow::on_command(std::string_view controller_id, std::int64_t receive_ns) {
  owner_ = controller_id;
  last_command_ns_ = receive_ns;
  reopened_ns_ = 0;
  backoff_ = 1;
}

void OwnerFollow::on_state(std::string_view applied_controller, std::uint64_t applied_command_seq,
                           std::int64_t receive_ns) {
  if (applied_controller.empty() || applied_controller == FailoverPolicy::kSafeAction) return;
  const bool fresh = applied_controller != applied_ || applied_command_seq != applied_seq_;
  if (fresh && applied_controller != owner_) other_applied_ns_ = receive_ns;
  applied_ = applied_controller;
  applied_seq_ = applied_command_seq;
}

bool OwnerFollow::reopen_due(std::int64_t now_ns) const {
  if (reopened_ns_ != 0) {
    // Re-created, and no command since: again after `retry`, if the plant still flies on another.
    const std::int64_t retry =
        retry_ns_ > std::numeric_limits<std::int64_t>::max() / backoff_ ? std::numeric_limits<std::int64_t>::max()
                                                                         : retry_ns_ * backoff_;
    return now_ns - reopened_ns_ >= retry && other_applied_ns_ > reopened_ns_;
  }
  return !owner_.empty() && other_applied_ns_ > last_command_ns_ && now_ns - last_command_ns_ >= silence_ns_;
}

void OwnerFollow::reopened(std::int64_t now_ns) {
  if (reopened_ns_ != 0) backoff_ = std::min(2 * backoff_, kMaxBackoff);  // the last one brought nothing
  reopened_ns_ = std::max<std::int64_t>(now_ns, 1);
  ++reopens_;
}

}  // namespace skyarm::supervision
