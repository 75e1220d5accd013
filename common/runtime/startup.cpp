#include "common/runtime/startup.h"

#include <algorithm>
#include <chrono>

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include "common/runtime/shutdown.h"

namespace skyarm::runtime {

void StartupWait::require(std::string what, std::function<int()> current, int required,
                          std::function<std::string()> detail) {
  requirements_.push_back({std::move(what), std::move(current), required, std::move(detail)});
}

std::vector<std::string> StartupWait::missing() const {
  std::vector<std::string> out;
  for (const auto& r : requirements_) {
    const int now = r.current();
    if (now < r.required) {
      out.push_back(r.what + ": " + std::to_string(now) + " of " + std::to_string(r.required) +
                    (r.detail ? " (" + r.detail() + ")" : ""));
    }
  }
  return out;
}

namespace {
std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}
}  // namespace

bool StartupWait::wait(double timeout_s, Waker& waker) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto deadline = timeout_s > 0 ? start + std::chrono::duration_cast<Clock::duration>(
                                                    std::chrono::duration<double>(timeout_s))
                                      : Clock::time_point::max();
  const auto& opts = participant_.options();
  const bool may_retry = opts.security_dir.has_value() && opts.startup_retry_s > 0 &&
                         (timeout_s <= 0 || opts.startup_retry_s < timeout_s);
  const auto retry_at = may_retry ? start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(opts.startup_retry_s))
                                  : Clock::time_point::max();
  auto next_report = start;
  for (;;) {
    const auto gen = waker.generation();
    if (stop_requested()) return false;
    const auto miss = missing();
    if (miss.empty()) {
      spdlog::info("startup: all peers present after {:.2f} s",
                   std::chrono::duration<double>(Clock::now() - start).count());
      return true;
    }
    const auto now = Clock::now();
    if (now >= deadline) {
      // Secured: every peer with its GUID and whether it was authorized (which side of a
      // stuck pair this is, docs/security.md).
      const auto peers = participant_.discovered_participants();
      throw StartupTimeout("startup timeout after " + std::to_string(timeout_s) +
                           " s, still waiting for: " + join(miss, "; ") +
                           ". Participants discovered on domain " +
                           std::to_string(participant_.domain_id()) + ": " +
                           (opts.security_dir ? participant_.describe_peers()
                            : peers.empty()   ? std::string("none")
                                              : join(peers, ", ")));
    }
    if (now >= retry_at) {
      const double waited = std::chrono::duration<double>(now - start).count();
      throw StartupStalled("secured start stalled: still waiting after " + fmt::format("{:.1f}", waited) +
                               " s for: " + join(miss, "; ") + ". This participant " +
                               participant_.guid() + ", peers: " + participant_.describe_peers(),
                           waited);
    }
    if (now >= next_report) {
      spdlog::info("waiting for: {}", join(miss, "; "));
      next_report = now + std::chrono::seconds(2);
    }
    // Matches arrive through endpoint listeners (which notify `waker`); poll as a backstop.
    waker.wait_for_change(gen, std::min({deadline, retry_at, now + std::chrono::milliseconds(20)}));
  }
}

}  // namespace skyarm::runtime
