#include "common/supervision/handover.h"

#include <algorithm>
#include <utility>

#include "common/config/duration.h"

namespace skyarm::supervision {
namespace {

double seconds(Handover::Duration d) { return config::to_seconds(d.count()); }

}  // namespace

Handover::Handover(const Options& options) : options_(options), blend_(options.blend_time) {}

void Handover::request(std::uint64_t id, std::string controller, Duration published_wall, Duration received) {
  request_ = Request{id, std::move(controller), published_wall, received};
}

Handover::Fresh Handover::fresh(const std::string& controller, const VectorN& u, Duration received, long k,
                                Duration t, Duration now, Duration wall_now, const VectorN& last_applied) {
  Fresh out;
  if (fresh_k_ >= 0) {
    const Duration gap = now - fresh_at_;
    const long gap_steps = k - fresh_k_;
    max_gap_ = std::max(max_gap_, gap);
    max_gap_steps_ = std::max(max_gap_steps_, gap_steps);
    if (controller == fresh_controller_) {
      step_change_.add((u - fresh_u_).norm());
      max_owner_gap_ = std::max(max_owner_gap_, gap);
      max_owner_gap_steps_ = std::max(max_owner_gap_steps_, gap_steps);
    } else {
      OwnerChange c;
      c.from = fresh_controller_;
      c.to = controller;
      c.t = seconds(t);
      c.gap = seconds(gap);
      c.gap_steps = gap_steps;
      c.jump = (u - fresh_u_).norm();
      const bool requested = request_.id != kNoRequest && request_.controller == c.to &&
                             now - request_.received <= options_.request_window;
      if (requested) {
        c.request_id = request_.id;
        c.switch_time = seconds(wall_now - request_.published_wall);
        request_ = Request{};
      } else {
        c.switch_time = seconds(now - fresh_received_);
      }
      ++count_;
      out.closed = close(t, true);  // a change inside a blend: the previous one ends here
      open_blended_ = t >= options_.blend_time;
      if (open_blended_) blend_.start(last_applied, u, t);
      open_change_ = c;
      open_ = true;
      open_k_ = k;
      out.opened = std::move(c);
    }
  }
  fresh_controller_ = controller;
  fresh_u_ = u;
  fresh_at_ = now;
  fresh_received_ = received;
  fresh_k_ = k;
  return out;
}

Handover::VectorN Handover::apply(const VectorN& u_new, long k, Duration t, const VectorN& last_applied,
                                  bool leaving_safe) {
  if (leaving_safe && k > 0) blend_.start(last_applied, u_new, t);
  const VectorN u = blend_.apply(u_new, t);
  if (open_) {
    open_change_.applied_jump = std::max(open_change_.applied_jump, (u - last_applied).norm());
    if (k > open_k_) open_change_.own_step = std::max(open_change_.own_step, (u_new - last_u_new_).norm());
  }
  last_u_new_ = u_new;
  return u;
}

std::optional<OwnerChange> Handover::close(Duration t, bool force) {
  if (!open_ || (!force && blend_.active(t))) return std::nullopt;
  open_ = false;
  OwnerChange& c = open_change_;
  c.bound = open_blended_ ? blend_.step_bound(c.own_step, options_.period) : c.jump + c.own_step;
  if (changes_.size() < 1000) changes_.push_back(c);
  return c;
}

void Handover::reset() {
  fresh_controller_.clear();
  fresh_at_ = fresh_received_ = Duration{0};
  fresh_k_ = -1;
  blend_ = CommandBlend(options_.blend_time);  // a reset starts without a blend
  open_ = false;
}

}  // namespace skyarm::supervision
