#include "common/supervision/failover_policy.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace skyarm::supervision {

namespace {
std::string ms(Duration d) { return std::to_string(std::chrono::duration<double, std::milli>(d).count()) + " ms"; }
}  // namespace

const char* to_string(WriteReason r) {
  switch (r) {
    case WriteReason::kOwner: return "owner";
    case WriteReason::kStrongest: return "strongest";
    case WriteReason::kPlantSafe: return "plant safe";
    case WriteReason::kSameLaw: return "same-law standby";
    case WriteReason::kConfirmedSilence: return "owner silent (confirmed)";
    case WriteReason::kWithheld: return "withheld";
  }
  return "?";
}

FailoverPolicy::FailoverPolicy(std::string self_id, std::string self_law, int strength, FailoverConfig config)
    : id_(std::move(self_id)), law_(std::move(self_law)), strength_(strength), config_(config) {
  if (config_.confirm_time <= Duration{0}) {
    throw std::invalid_argument("confirm_time = " + ms(config_.confirm_time) + ": must be > 0");
  }
  if (config_.confirm_time >= config_.peer_timeout) {
    throw std::invalid_argument("confirm_time = " + ms(config_.confirm_time) + ": must be < peer_timeout (" +
                                ms(config_.peer_timeout) + ")");
  }
}

void FailoverPolicy::on_peer(const std::string& id, const std::string& law, int strength, Duration now) {
  if (id == id_) return;
  Peer& p = peers_[id];
  p.law = law;
  p.strength = strength;
  p.last_seen = std::max(p.last_seen, now);
  if (strength > strength_) outranked_ = true;
}

bool FailoverPolicy::strongest(Duration now, Duration extra) const {
  for (const auto& [id, p] : peers_) {
    if (p.strength > strength_ && now - p.last_seen < config_.peer_timeout + extra) return false;
  }
  return true;
}

int FailoverPolicy::strongest_live_peer(Duration now, Duration extra) const {
  int best = -1;
  for (const auto& [id, p] : peers_) {
    if (now - p.last_seen < config_.peer_timeout + extra) best = std::max(best, p.strength);
  }
  return best;
}

int FailoverPolicy::max_known_strength() const {
  int top = strength_;
  for (const auto& [id, p] : peers_) top = std::max(top, p.strength);
  return top;
}

bool FailoverPolicy::above_all_known() const {
  for (const auto& [id, p] : peers_) {
    if (p.strength >= strength_) return false;
  }
  return true;
}

Decision FailoverPolicy::decide(const std::string& applied, Duration applied_age, Duration now) const {
  if (applied == id_) return {true, WriteReason::kOwner};
  const bool top = strongest(now);
  if (top && (applied.empty() || requested_ || !outranked_)) return {true, WriteReason::kStrongest};
  if (applied.empty()) return {false, WriteReason::kWithheld};  // the loop closes on the strongest
  if (applied == kSafeAction) return {true, WriteReason::kPlantSafe};
  const auto owner = peers_.find(applied);
  if (owner != peers_.end() && owner->second.law == law_) return {true, WriteReason::kSameLaw};
  // Silent on both clocks: the command the plant applies is that old, and no status of the
  // owner arrived for as long (a starved owner whose late commands still arrive is not silent).
  const bool status_silent = owner == peers_.end() || now - owner->second.last_seen > config_.confirm_time;
  if (applied_age > config_.confirm_time && status_silent) return {true, WriteReason::kConfirmedSilence};
  return {false, WriteReason::kWithheld};
}

}  // namespace skyarm::supervision
