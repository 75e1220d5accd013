#include "common/supervision/plant_supervisor.h"

#include <cstdio>

namespace skyarm::supervision {

const char* to_string(Rejection r) {
  switch (r) {
    case Rejection::kNone: return "none";
    case Rejection::kConfig: return "configuration mismatch";
    case Rejection::kInvalid: return "invalid";
    case Rejection::kEpoch: return "wrong epoch";
    case Rejection::kUnknownState: return "unknown state";
    case Rejection::kOutOfOrder: return "out of order";
    case Rejection::kStale: return "stale";
  }
  return "?";
}

GateVerdict CommandGate::offer(const CommandCandidate& c, std::uint32_t plant_epoch, std::uint64_t newest_state,
                               bool fenced) {
  if (fenced) return {Rejection::kConfig, "its configuration differs from the plant's"};
  if (!c.invalid.empty()) return {Rejection::kInvalid, c.invalid};
  if (c.epoch != plant_epoch) {
    return {Rejection::kEpoch, "epoch " + std::to_string(c.epoch) + ", plant epoch " + std::to_string(plant_epoch)};
  }
  if (c.state_seq == kNoState || c.state_seq > newest_state) {
    return {Rejection::kUnknownState,
            "state_seq " + (c.state_seq == kNoState ? std::string("none") : std::to_string(c.state_seq)) +
                " not published yet"};
  }
  if (have_ && c.state_seq < good_state_seq_) {
    return {Rejection::kOutOfOrder, "computed from state " + std::to_string(c.state_seq) +
                                        ", already holding one from state " + std::to_string(good_state_seq_)};
  }
  if (check_age_ && c.state_published && c.received - *c.state_published > stale_after_) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "computed from a state published %.3f ms ago",
                  std::chrono::duration<double, std::milli>(c.received - *c.state_published).count());
    return {Rejection::kStale, buf};
  }
  have_ = true;
  good_state_seq_ = c.state_seq;
  good_received_ = c.received;
  return {};
}

PlantHealth supervise(std::chrono::nanoseconds silence, std::chrono::nanoseconds hold_after,
                      std::chrono::nanoseconds safe_after) {
  if (silence <= hold_after) return PlantHealth::kNormal;
  if (silence <= safe_after) return PlantHealth::kHolding;
  return PlantHealth::kSafe;
}

}  // namespace skyarm::supervision
