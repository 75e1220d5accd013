#include "common/monitor/monitor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "common/config/duration.h"

namespace skyarm::monitor {

namespace {

constexpr const char* kPeriodicTopics[] = {kStateTopic, kTruthTopic, kEstimateTopic, kCommandTopic};
/// Links always present in the report (count 0 when nothing was measured).
constexpr const char* kReportLinks[] = {"state",     "truth",            "estimate",          "command",
                                        "state_to_command", "state_to_estimate", "loop", "plant_loop"};
/// The links whose latency is cause evidence: measured in the senders' own times, so the same
/// for every receiver (the others are this receiver's arrival latency).
constexpr const char* kCauseLinks[] = {"state_to_estimate", "state_to_command", "loop"};

bool is_periodic(const std::string& topic) {
  for (const char* t : kPeriodicTopics)
    if (topic == t) return true;
  return false;
}

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a, b, c);
  return buf;
}

/// ||a - b||, or NaN if the sizes differ or are 0.
double distance(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.empty()) return std::nan("");
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(sum);
}

double norm(const std::vector<double>& a) {
  if (a.empty()) return std::nan("");
  double sum = 0.0;
  for (double v : a) sum += v * v;
  return std::sqrt(sum);
}

}  // namespace

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kHeld: return "held";
    case Verdict::kBroken: return "broken";
    case Verdict::kPending: return "pending";
    case Verdict::kNotChecked: return "not_checked";
  }
  return "?";
}

const char* to_string(Cause c) {
  switch (c) {
    case Cause::kNone: return "none";
    case Cause::kLatency: return "latency";
    case Cause::kDisturbanceRate: return "disturbance_rate";
    case Cause::kSaturation: return "saturation";
    case Cause::kNotStarted: return "not_started";
    case Cause::kOther: return "other";
    case Cause::kHostTiming: return "host_timing";
    case Cause::kNetwork: return "network";
  }
  return "?";
}

const char* to_string(Level l) {
  switch (l) {
    case Level::kNone: return "none";
    case Level::kHeld: return "held";
    case Level::kDegraded: return "degraded";
    case Level::kLost: return "lost";
  }
  return "?";
}

const char* to_string(AlarmKind k) {
  switch (k) {
    case AlarmKind::kDeadlineMiss: return "deadline_miss";
    case AlarmKind::kStartTimeout: return "start_timeout";
    case AlarmKind::kPromiseBroken: return "promise_broken";
    case AlarmKind::kCleared: return "cleared";
    case AlarmKind::kConfigMismatch: return "config_mismatch";
  }
  return "?";
}

void MonitorConfig::validate() const {
  auto need = [](bool ok, const char* field, double value, const char* rule) {
    if (!ok) {
      throw std::invalid_argument(std::string("monitor config: ") + field + " = " + fmt("%g", value) +
                                  ": " + rule);
    }
  };
  need(observer_band > 0 && std::isfinite(observer_band), "observer_band", observer_band, "must be > 0");
  need(tracking_band > 0 && std::isfinite(tracking_band), "tracking_band", tracking_band, "must be > 0");
  need(observer_operational_tolerance > 0 && std::isfinite(observer_operational_tolerance),
       "observer_operational_tolerance", observer_operational_tolerance, "must be > 0");
  need(tracking_operational_tolerance > 0 && std::isfinite(tracking_operational_tolerance),
       "tracking_operational_tolerance", tracking_operational_tolerance, "must be > 0");
  need(observer_persistence_s >= 0, "observer_persistence_s", observer_persistence_s, "must be >= 0");
  need(tracking_persistence_s >= 0, "tracking_persistence_s", tracking_persistence_s, "must be >= 0");
  need(latency_budget_s > 0, "latency_budget_s", latency_budget_s, "must be > 0");
  need(latency_quantile >= 0 && latency_quantile <= 1, "latency_quantile", latency_quantile, "must be in [0, 1]");
  need(window_s > 0, "window_s", window_s, "must be > 0");
  need(window_misses >= 1, "window_misses", window_misses, "must be >= 1");
  need(start_timeout_s > 0, "start_timeout_s", start_timeout_s, "must be > 0");
  need(deadline_period_s > 0, "deadline_period_s", deadline_period_s, "must be > 0");
  need(clear_after_s >= 0, "clear_after_s", clear_after_s, "must be >= 0");
  need(max_rate_dt_s > 0, "max_rate_dt_s", max_rate_dt_s, "must be > 0");
  for (const auto& t : required_topics) {
    if (!is_periodic(t) && t != kReferenceTopic) {
      throw std::invalid_argument("monitor config: required_topics: '" + t +
                                  "' is not a loop topic (state, truth, estimate, reference, command)");
    }
  }
}

// ---------------------------------------------------------------------------------------------

double Monitor::Filter::push(double t, double v, double span) {
  while (!q.empty() && q.back().second >= v) q.pop_back();
  q.emplace_back(t, v);
  while (q.size() > 1 && q.front().first < t - span) q.pop_front();
  return q.front().second;
}

Monitor::Monitor(const MonitorConfig& config, std::int64_t start_wall_ns)
    : config_(config), start_ns_(start_wall_ns), last_wall_ns_(start_wall_ns),
      state_publish_ns_(kRing, 0), state_publish_seq_(kRing, kNoInput), truth_delta_(kRing),
      truth_seq_(kRing, kNoInput) {
  config_.validate();
  const double span = config_.window_s + std::max(config_.observer_persistence_s, config_.tracking_persistence_s) + 1.0;
  late_sender_window_.set_span(span);
  stale_command_window_.set_span(span);
  rate_window_.set_span(span);
  saturation_window_.set_span(span);
  for (const char* link : kReportLinks) latency_[link];
  for (const char* link : kCauseLinks) latency_window_[link].set_span(span);
}

void Monitor::raise(Alarm a) {
  if (a.kind != AlarmKind::kCleared) a.alarm_id = next_alarm_id_++;
  alarms_.push_back(std::move(a));
}

std::vector<Alarm> Monitor::take_new_alarms() {
  std::vector<Alarm> out(alarms_.begin() + static_cast<std::ptrdiff_t>(alarms_taken_), alarms_.end());
  alarms_taken_ = alarms_.size();
  return out;
}

void Monitor::add_latency(const std::string& link, double seconds, std::int64_t publish_ns) {
  latency_[link].add(seconds);
  const auto w = latency_window_.find(link);
  if (w != latency_window_.end()) w->second.push(config::to_seconds(publish_ns), seconds);
}

void Monitor::clear_episode(const std::string& topic, const std::string& writer, WriterAccount& wa,
                            std::int64_t wall_ns, const char* why) {
  Alarm a;
  a.kind = AlarmKind::kCleared;
  a.cause = wa.last_cause;
  a.alarm_id = *wa.open_alarm;
  a.subject = topic;
  a.writer = writer;
  a.value = static_cast<double>(wa.episode_misses);
  a.bound = config_.deadline_period_s;
  a.t_check = latest_sim_time_;
  a.wall_ns = wall_ns;
  a.detail = "samples from '" + writer + "' on " + topic + " " + why + " after " +
             std::to_string(wa.episode_misses) + " deadline miss(es), last cause " + to_string(wa.last_cause);
  raise(a);
  wa.open_alarm.reset();
  wa.episode_misses = 0;
  wa.recovering = false;
}

void Monitor::add_miss(TopicAccount& ta, const std::string& topic, const std::string& writer,
                       std::uint64_t count, std::int64_t wall_ns) {
  if (count == 0) return;
  ta.misses += count;
  WriterAccount& wa = ta.writers[writer];
  wa.misses += count;
  wa.last_miss_ns = wall_ns;
  // A miss after the writer resumed is a new silence.
  if (wa.open_alarm && wa.recovering && wall_ns >= wa.recovering_since_ns) {
    clear_episode(topic, writer, wa, wall_ns, "flowed again briefly");
  }
  wa.episode_misses += count;
  if (!wa.open_alarm) {
    Alarm a;
    a.kind = AlarmKind::kDeadlineMiss;
    a.cause = Cause::kNone;  // decided when the writer's next sample arrives (end_gap)
    a.subject = topic;
    a.writer = writer;
    a.value = config::to_seconds(wall_ns - ta.last_sample_ns);
    a.bound = config_.deadline_period_s;
    a.t_check = latest_sim_time_;
    a.wall_ns = wall_ns;
    a.detail = "no sample from '" + writer + "' on " + topic + " for " + fmt("%.1f", a.value * 1e3) +
               " ms on the monitor's clock (deadline " + fmt("%.1f", config_.deadline_period_s * 1e3) + " ms)";
    raise(a);
    wa.open_alarm = alarms_.back().alarm_id;
    ta.gap_alarm = alarms_.size() - 1;
  }
}

void Monitor::end_gap(TopicAccount& ta, const std::string& topic, std::int64_t wall_ns, std::int64_t publish_ns,
                      bool resumed) {
  const double gap = config::to_seconds(wall_ns - ta.last_sample_ns);
  const auto k = static_cast<std::uint64_t>(std::max(0.0, std::floor(gap / config_.deadline_period_s)));
  if (resumed && k > ta.gap_misses_counted) add_miss(ta, topic, ta.last_writer, k - ta.gap_misses_counted, wall_ns);
  const std::uint64_t misses = resumed ? std::max(k, ta.gap_misses_counted) : ta.gap_misses_counted;
  ta.gap_misses_counted = 0;
  if (misses == 0) {
    ta.gap_alarm.reset();
    return;
  }
  MissEpisode e;
  e.topic = topic;
  e.writer = ta.last_writer;
  e.misses = misses;
  e.arrival_gap_s = gap;
  e.start_ns = ta.last_sample_ns;
  WriterAccount& wa = ta.writers[ta.last_writer];
  std::string why;
  if (!resumed) {
    e.cause = Cause::kNone;
    unresolved_misses_[topic] += misses;
    why = "; the writer had not resumed when monitoring ended";
  } else {
    e.publish_gap_s = config::to_seconds(publish_ns - ta.last_publish_ns);
    const bool host = e.publish_gap_s > config_.deadline_period_s;
    e.cause = host ? Cause::kHostTiming : Cause::kNetwork;
    (host ? ta.host_misses : ta.network_misses) += misses;
    (host ? wa.host_misses : wa.network_misses) += misses;
    wa.last_cause = e.cause;
    why = host ? "; cause host_timing: the sender's publish times are " + fmt("%.1f", e.publish_gap_s * 1e3) +
                     " ms apart (it was late)"
               : "; cause network: the sender published " + fmt("%.1f", e.publish_gap_s * 1e3) +
                     " ms apart, the samples arrived " + fmt("%.1f", gap * 1e3) + " ms apart";
  }
  if (ta.gap_alarm && *ta.gap_alarm < alarms_.size()) {
    Alarm& a = alarms_[*ta.gap_alarm];
    a.cause = e.cause;
    a.value = gap;  // the whole silence; the detail keeps how long it was when raised
    a.detail += "; the silence lasted " + fmt("%.1f", gap * 1e3) + " ms" + why;
  }
  ta.gap_alarm.reset();
  if (episodes_.size() < kMaxEpisodes) episodes_.push_back(e);
  else ++episodes_dropped_;
}

void Monitor::record_deadline_missed(const std::string& topic, std::uint64_t count) {
  topics_[topic].dds_events += count;
}

void Monitor::sample_seen(const std::string& topic, const Meta& m) {
  const std::int64_t wall = wall_of(m);
  last_wall_ns_ = std::max(last_wall_ns_, wall);
  newest_publish_ns_ = std::max(newest_publish_ns_, m.publish_ns);
  TopicAccount& ta = topics_[topic];
  {
    // A late sender, from its own publish times: the same for every receiver of both samples.
    WriterAccount& wa = ta.writers[m.source_id];
    if (config_.check_deadlines && is_periodic(topic) && wa.last_seq && m.seq > *wa.last_seq) {
      // Samples this receiver lost (a jump in seq) were published on time as far as it knows.
      const double lost = static_cast<double>(m.seq - *wa.last_seq - 1) * control_period_s_;
      const double gap = config::to_seconds(m.publish_ns - wa.last_publish_ns) - lost;
      const auto k = static_cast<std::uint64_t>(std::max(0.0, std::floor(gap / config_.deadline_period_s)));
      if (k > 0) {
        wa.late_sender_misses += k;
        ta.late_sender_misses += k;
        // Dated when the first miss fell due, so a silence that began before a broken check
        // counts for it.
        late_sender_window_.push(config::to_seconds(wa.last_publish_ns) + config_.deadline_period_s, static_cast<double>(k));
      }
    }
    wa.last_seq = m.seq;
    wa.last_publish_ns = m.publish_ns;
  }
  if (config_.check_deadlines && is_periodic(topic) && ta.last_sample_ns != 0) {
    end_gap(ta, topic, wall, m.publish_ns, true);
  }
  ta.last_sample_ns = wall;
  ta.last_publish_ns = m.publish_ns;
  ++ta.samples;
  if (ta.first_sample_ns == 0) ta.first_sample_ns = wall;
  ta.last_writer = m.source_id;
  ta.last_sim_time = m.sim_time;
  WriterAccount& wa = ta.writers[m.source_id];
  wa.last_sample_ns = wall;
  if (wa.open_alarm && !wa.recovering) {
    wa.recovering = true;
    wa.recovering_since_ns = wall;
  }
  if (ta.start_alarm) {
    Alarm a;
    a.kind = AlarmKind::kCleared;
    a.alarm_id = *ta.start_alarm;
    a.subject = topic;
    a.writer = m.source_id;
    a.value = config::to_seconds(wall - start_ns_);
    a.bound = config_.start_timeout_s;
    a.t_check = m.sim_time;
    a.wall_ns = wall;
    a.detail = "first sample on " + topic + " from '" + m.source_id + "' " + fmt("%.2f", a.value) +
               " s after the start";
    raise(a);
    ta.start_alarm.reset();
    started_late_.push_back(topic);
  }
}

void Monitor::tick(std::int64_t wall_ns) {
  last_wall_ns_ = std::max(last_wall_ns_, wall_ns);
  const std::int64_t now = last_wall_ns_;
  if (!watchdog_fired_ && config::to_seconds(now - start_ns_) >= config_.start_timeout_s) {
    watchdog_fired_ = true;
    for (const auto& topic : config_.required_topics) {
      TopicAccount& ta = topics_[topic];
      if (ta.samples > 0) continue;
      watchdog_missing_.push_back(topic);
      Alarm a;
      a.kind = AlarmKind::kStartTimeout;
      a.cause = Cause::kNotStarted;
      a.subject = topic;
      a.value = config::to_seconds(now - start_ns_);
      a.bound = config_.start_timeout_s;
      a.t_check = latest_sim_time_;
      a.wall_ns = now;
      a.detail = "no publisher of " + topic + " produced a first sample within " +
                 fmt("%.1f", config_.start_timeout_s) + " s";
      raise(a);
      ta.start_alarm = alarms_.back().alarm_id;
    }
  }
  for (auto& [topic, ta] : topics_) {
    if (config_.check_deadlines && is_periodic(topic) && ta.last_sample_ns != 0 && !finished_) {
      // An ongoing silence: its misses count (and alarm) now; its cause when it ends.
      const double gap = config::to_seconds(now - ta.last_sample_ns);
      const auto k = static_cast<std::uint64_t>(std::max(0.0, std::floor(gap / config_.deadline_period_s)));
      if (k > ta.gap_misses_counted) {
        add_miss(ta, topic, ta.last_writer, k - ta.gap_misses_counted, now);
        ta.gap_misses_counted = k;
      }
    }
    for (auto& [writer, wa] : ta.writers) {
      if (!wa.open_alarm || !wa.recovering) continue;
      if (config::to_seconds(now - wa.recovering_since_ns) < config_.clear_after_s) continue;
      clear_episode(topic, writer, wa, now, "flowing again");
    }
  }
}

std::int64_t Monitor::next_due_ns() const {
  std::int64_t due = std::numeric_limits<std::int64_t>::max();
  if (finished_) return due;
  if (!watchdog_fired_) due = start_ns_ + config::from_seconds(config_.start_timeout_s).count();
  const std::int64_t deadline = config::from_seconds(config_.deadline_period_s).count();
  const std::int64_t clear = config::from_seconds(config_.clear_after_s).count();
  // tick() decides in double seconds: 1 us later than the exact instant, so that the wake-up
  // never falls just short of what it was for (and the loop spins).
  constexpr std::int64_t kMargin = 1000;
  for (const auto& [topic, ta] : topics_) {
    if (config_.check_deadlines && is_periodic(topic) && ta.last_sample_ns != 0) {
      const auto next = static_cast<std::int64_t>(ta.gap_misses_counted + 1);
      due = std::min(due, ta.last_sample_ns + next * deadline + kMargin);
    }
    for (const auto& [writer, wa] : ta.writers) {
      if (wa.open_alarm && wa.recovering) due = std::min(due, wa.recovering_since_ns + clear + kMargin);
    }
  }
  return due;
}

// ---------------------------------------------------------------------------------------------
// Epochs and promise records.

bool Monitor::accept_epoch(std::uint32_t epoch) {
  if (!epoch_) {
    epoch_ = epoch;
    return true;
  }
  if (epoch < *epoch_) {
    ++stale_epoch_samples_;
    return false;
  }
  if (epoch > *epoch_) {
    close(observer_, true);
    close(controller_, true);
    epoch_ = epoch;
    std::fill(state_publish_seq_.begin(), state_publish_seq_.end(), kNoInput);
    std::fill(truth_seq_.begin(), truth_seq_.end(), kNoInput);
    last_truth_.reset();
    truth_seen_in_epoch_ = false;
    newest_truth_seq_ = 0;
    unmatched_estimates_ += pending_estimates_.size();
    pending_estimates_.clear();
    rate_window_.clear();
    saturation_window_.clear();
    last_state_.reset();
    last_applied_.reset();
    loop_stop_.reset();
    pending_links_.clear();
    observer_contract_.reset();
    active_contract_.reset();
  }
  return true;
}

std::size_t Monitor::open_promise(Promise p) {
  promises_.push_back(std::move(p));
  return promises_.size() - 1;
}

void Monitor::close(Open& open, bool superseded) {
  if (!open.index) return;
  settle_causes(true);  // a broken check's cause belongs in the record being closed
  const std::size_t idx = *open.index;
  Promise& p = promises_[idx];
  open.index.reset();
  open.filter.clear();
  const bool churn = superseded && p.verdict != Verdict::kBroken && p.applicable &&
                     latest_sim_time_ - p.armed_at < config_.window_s;
  if (superseded && (p.last_check_time < 0.0 || churn)) {
    // Re-armed before anything was checked (e.g. a status just before arming): no record.
    promises_.erase(promises_.begin() + static_cast<std::ptrdiff_t>(idx));
    for (Open* o : {&observer_, &controller_})
      if (o->index && *o->index > idx) --*o->index;
    return;  // (no cause was pending: settled above, and a record with one is broken)
  }
  p.superseded = superseded;
  std::string why;
  if (p.verdict == Verdict::kBroken) {
    // latched
  } else if (!p.applicable) {
    p.verdict = Verdict::kNotChecked;
  } else if (p.checks_after_deadline > 0) {
    p.verdict = Verdict::kHeld;
    if (p.level == Level::kNone) p.level = Level::kHeld;
  } else if (latest_sim_time_ < p.deadline) {
    p.verdict = Verdict::kPending;
    why = superseded ? "re-armed before its deadline" : "the run ended before its deadline";
  } else {
    // The run went past the deadline and nothing could be checked (the observer fell silent,
    // the references stopped, ...): the promise was not kept.
    p.verdict = Verdict::kBroken;
    p.level = Level::kLost;
    std::string cause_why;
    p.cause = attribute(latest_sim_time_, newest_publish_ns_, 0.0, &cause_why);
    why = (p.kind == "observer" ? std::string("no matched estimate after the deadline")
                                : std::string("no state with a reference segment in force after the deadline")) +
          " (run until t = " + fmt("%.3f", latest_sim_time_) + " s); " + cause_why;
    Alarm a;
    a.kind = AlarmKind::kPromiseBroken;
    a.cause = p.cause;
    a.subject = p.subject;
    a.writer = p.kind == "observer" ? observer_writer_ : p.subject;
    a.value = 0.0;
    a.bound = p.band;
    a.t_check = latest_sim_time_;
    a.wall_ns = last_wall_ns_;
    a.detail = why;
    raise(a);
  }
  std::string d = p.detail;
  if (p.applicable && p.checks_after_deadline > 0) {
    d += (d.empty() ? "" : "; ") + std::to_string(p.checks_after_deadline) + " checks after the deadline (" +
         std::to_string(p.violations_after_deadline) + " over the band), raw p50 " +
         fmt("%.3g", p.raw_after_deadline.p50()) + ", p99 " + fmt("%.3g", p.raw_after_deadline.p99()) + ", max " +
         fmt("%.3g", p.worst_after_deadline.value_or(0.0));
    if (p.kind == "observer") d += std::string(", from ") + (p.source.empty() ? "truth" : p.source);
  }
  if (!why.empty()) d += (d.empty() ? "" : "; ") + why;
  if (superseded && why.empty()) d += (d.empty() ? "" : "; ") + std::string("closed by a re-arm");
  p.detail = d;
}

void Monitor::promise_alarm(const Promise& p, double value, double bound, double t, std::int64_t wall_ns) {
  Alarm a;
  a.kind = AlarmKind::kPromiseBroken;
  a.cause = p.cause;
  a.subject = p.subject;
  a.writer = p.kind == "observer" ? observer_writer_ : p.subject;
  a.value = value;
  a.bound = bound;
  a.t_check = t;
  a.wall_ns = wall_ns;
  a.detail = p.detail;
  raise(a);
}

void Monitor::check(Open& open, double t, double value, std::int64_t publish_ns, double persistence) {
  if (!open.index || !std::isfinite(t)) return;
  if (!std::isfinite(value)) value = kNonFinite;  // a diverged state or estimate: as bad as it gets
  Promise& p = promises_[*open.index];
  p.last_check_time = std::max(p.last_check_time, t);
  const double persistent = open.filter.push(t, value, persistence);
  if (t < p.deadline) return;
  ++p.checks_after_deadline;
  p.raw_after_deadline.add(value);
  p.worst_after_deadline = std::max(p.worst_after_deadline.value_or(0.0), value);
  p.operational_worst_after_deadline = std::max(p.operational_worst_after_deadline.value_or(0.0), persistent);
  if (p.level == Level::kNone) p.level = Level::kHeld;
  const char* quantity = p.kind == "observer" ? (p.source == "S" ? "||S||" : "||delta - delta_hat||") : "max_i |w_i|";
  if (value > p.band) {
    ++p.violations_after_deadline;
    if (p.verdict != Verdict::kBroken) {
      p.verdict = Verdict::kBroken;
      p.first_violation_t = t;
      if (p.level == Level::kHeld) p.level = Level::kDegraded;
      PendingCause pc;
      pc.promise = *open.index;
      pc.t = t;
      pc.publish_ns = publish_ns;
      pc.value = value;
      pc.bound = p.band;
      pc.detail = std::string(quantity) + " = " + fmt("%.4g", value) + " > band " + fmt("%.4g", p.band) + " at t = " +
                  fmt("%.3f", t) + " s (deadline " + fmt("%.3f", p.deadline) + " s)";
      pending_causes_.push_back(std::move(pc));
    }
  }
  if (persistent > p.tolerance && p.level != Level::kLost) {
    p.level = Level::kLost;
    p.lost_at_t = t;
    PendingCause pc;
    pc.promise = *open.index;
    pc.lost = true;
    pc.t = t;
    pc.publish_ns = publish_ns;
    pc.persistence = persistence;
    pc.value = persistent;
    pc.bound = p.tolerance;
    pc.detail = std::string("LOST: ") + quantity + " stayed over the operational tolerance " + fmt("%.4g", p.tolerance) +
                " for " + fmt("%.3f", persistence) + " s (" + fmt("%.4g", persistent) + ") at t = " + fmt("%.3f", t) + " s";
    pending_causes_.push_back(std::move(pc));
  }
}

bool Monitor::evidence_complete(std::int64_t publish_ns) const {
  if (newest_publish_ns_ - publish_ns >= config::from_seconds(kCauseSettle_s).count()) return true;
  // Every writer of a loop topic heard from lately has sent a sample published after it: its
  // earlier samples are all in (a writer's samples arrive in order).
  const std::int64_t recent = publish_ns - config::from_seconds(2 * kCauseSettle_s).count();
  for (const auto& [topic, ta] : topics_) {
    if (!is_periodic(topic)) continue;
    for (const auto& [writer, wa] : ta.writers) {
      if (wa.last_publish_ns >= recent && wa.last_publish_ns < publish_ns) return false;
    }
  }
  return true;
}

void Monitor::settle_causes(bool force) {
  if (loop_stop_ && !loop_stop_->settled && (force || evidence_complete(loop_stop_->publish_ns))) {
    // While the evidence of the moment the loop stopped is still in the windows.
    loop_stop_->cause = attribute_window(loop_stop_->t, loop_stop_->publish_ns, 0.0, &loop_stop_->why);
    loop_stop_->settled = true;
  }
  while (!pending_causes_.empty()) {
    const PendingCause& pc = pending_causes_.front();
    if (!force && !evidence_complete(pc.publish_ns)) return;
    const PendingCause done = pc;
    pending_causes_.pop_front();
    settle(done);
  }
}

void Monitor::settle(const PendingCause& pc) {
  Promise& p = promises_[pc.promise];
  std::string why;
  const Cause c = attribute(pc.t, pc.publish_ns, pc.persistence, &why);
  p.detail += (p.detail.empty() ? "" : "; ") + pc.detail + "; " + why;
  if (!pc.lost) p.cause = c;
  Promise copy = p;
  copy.cause = c;
  promise_alarm(copy, pc.value, pc.bound, pc.t, last_wall_ns_);
}

Cause Monitor::attribute(double t, std::int64_t publish_ns, double persistence, std::string* out) const {
  // A loop that stopped applying commands (the plant's safe action) is explained by what
  // happened when it stopped, not by the silence since.
  if (last_applied_ && publish_ns - last_applied_->first > config::from_seconds(config_.deadline_period_s).count()) {
    const std::string stopped = "the plant has applied no command since t = " + fmt("%.3f", last_applied_->second) +
                                " s; then, ";
    if (loop_stop_ && loop_stop_->settled) {
      *out = stopped + loop_stop_->why;
      return loop_stop_->cause;
    }
    std::string text;
    const Cause c = attribute_window(last_applied_->second, last_applied_->first, persistence, &text);
    *out = stopped + text;
    return c;
  }
  return attribute_window(t, publish_ns, persistence, out);
}

Cause Monitor::attribute_window(double t, std::int64_t publish_ns, double persistence, std::string* why) const {
  const double span = config_.window_s + persistence;
  const double at = config::to_seconds(publish_ns);
  for (const char* link : kCauseLinks) {
    const auto s = latency_window_.at(link).summarize(at - span, at, config_.latency_quantile);
    if (s.count > 0 && s.quantile > config_.latency_budget_s) {
      *why = "cause latency: " + std::string(link) + " latency q" + fmt("%.2f", config_.latency_quantile) + " = " +
             fmt("%.2f", s.quantile * 1e3) + " ms over the window > budget " +
             fmt("%.2f", config_.latency_budget_s * 1e3) + " ms" +
             (std::string(link) == "loop" ? " (the applied command's age less one control period)" : "");
      return Cause::kLatency;
    }
  }
  const auto host = late_sender_window_.summarize(at - span, at, 1.0);
  if (host.sum >= config_.window_misses) {
    *why = "cause host_timing: " + fmt("%.0f", host.sum) + " deadline miss(es) in a sender's own publish times in the " +
           fmt("%.2f", span) + " s window";
    return Cause::kHostTiming;
  }
  const auto net = stale_command_window_.summarize(at - span, at, 1.0);
  if (net.sum >= config_.window_misses) {
    *why = "cause network: the plant applied a command older than the deadline (or none) at " + fmt("%.0f", net.sum) +
           " step(s) in the " + fmt("%.2f", span) + " s window, its senders on time";
    return Cause::kNetwork;
  }
  if (observer_contract_) {
    const auto r = rate_window_.summarize(t - span, t, 1.0);
    if (r.count > 0 && r.max > observer_contract_->sigma) {
      *why = "cause disturbance_rate: max ||d delta/dt|| = " + fmt("%.3g", r.max) + " > sigma = " +
             fmt("%.3g", observer_contract_->sigma) + " in the window";
      return Cause::kDisturbanceRate;
    }
  }
  const auto sat = saturation_window_.summarize(t - span, t, 1.0);
  if (sat.count > 0) {
    *why = "cause saturation: " + std::to_string(sat.count) + " saturated state(s) in the window";
    return Cause::kSaturation;
  }
  *why = "cause other: loop latency within budget, no late sender or stale command in the window, disturbance "
         "rate within sigma, no saturation";
  return Cause::kOther;
}

// ---------------------------------------------------------------------------------------------
// Samples.

void Monitor::on_config(const ConfigSample& c) {
  ConfigAccount& a = configs_[c.meta.source_id];
  a.sample = c;
  a.compared_with.reset();
  compare_configs(wall_of(c.meta));
}

void Monitor::compare_configs(std::int64_t wall_ns) {
  const auto plant = configs_.find(plant_source_);
  if (plant == configs_.end()) return;
  const ConfigSample& ref = plant->second.sample;
  for (auto& [source, a] : configs_) {
    if (source == plant_source_ || a.compared_with == ref.fingerprint) continue;
    a.compared_with = ref.fingerprint;
    a.matches = a.sample.fingerprint == ref.fingerprint;
    a.differences.clear();
    if (a.matches) continue;
    std::string keys = "its keys were not sent";
    if (a.sample.entries && ref.entries) {
      a.differences = config::differences(*ref.entries, *a.sample.entries);
      keys = config::describe(a.differences, 4);
    }
    Alarm al;
    al.kind = AlarmKind::kConfigMismatch;
    al.cause = Cause::kOther;
    al.subject = source;
    al.writer = source;
    al.value = static_cast<double>(a.differences.size());
    al.t_check = latest_sim_time_;
    al.wall_ns = wall_ns;
    al.detail = "'" + source + "' runs with another configuration than the plant '" + plant_source_ + "' (" +
                std::to_string(a.differences.size()) + " keys): " + keys;
    raise(al);
  }
}

bool Monitor::configuration_consistent() const {
  for (const auto& [source, a] : configs_) {
    if (a.compared_with && !a.matches) return false;
  }
  return true;
}

void Monitor::on_state(const StateSample& s) {
  const SettleAfter settle_after{this};
  if (!s.meta.source_id.empty() && s.meta.source_id != plant_source_) {
    plant_source_ = s.meta.source_id;  // the state's writer is the plant
    for (auto& [source, a] : configs_) a.compared_with.reset();
    compare_configs(wall_of(s.meta));
  }
  sample_seen(kStateTopic, s.meta);
  if (!accept_epoch(s.meta.epoch)) return;
  if (s.meta.receive_ns != 0) add_latency("state", config::to_seconds(s.meta.receive_ns - s.meta.publish_ns), s.meta.publish_ns);
  const std::size_t slot = static_cast<std::size_t>(s.meta.seq % kRing);
  state_publish_ns_[slot] = s.meta.publish_ns;
  state_publish_seq_[slot] = s.meta.seq;
  if (!pending_links_.empty()) {
    std::vector<PendingLink> still;
    for (const auto& l : pending_links_) {
      if (l.state_seq == s.meta.seq) add_latency(l.link, config::to_seconds(l.publish_ns - s.meta.publish_ns), l.publish_ns);
      else if (l.state_seq > s.meta.seq) still.push_back(l);  // (older: that state was lost)
    }
    pending_links_.swap(still);
  }
  latest_sim_time_ = std::max(latest_sim_time_, s.meta.sim_time);
  if (s.saturated) saturation_window_.push(s.meta.sim_time, 1.0);
  if (last_state_ && s.meta.seq == last_state_->first + 1 && s.meta.sim_time > last_state_->second) {
    control_period_s_ = s.meta.sim_time - last_state_->second;
  }
  last_state_ = {s.meta.seq, s.meta.sim_time};
  if (config_.check_deadlines) {
    // The loop as the plant lived it: how old the command it applied was (its own clock).
    const double at = config::to_seconds(s.meta.publish_ns);
    if (s.applied_command_seq != kNoInput && s.applied_command_age >= 0.0) {
      if (!last_applied_ || s.meta.publish_ns > last_applied_->first) last_applied_ = {s.meta.publish_ns, s.meta.sim_time};
      loop_stop_.reset();
      latency_["loop"].add(s.applied_command_age);
      latency_window_.at("loop").push(at, s.applied_command_age - control_period_s_);
      if (s.applied_command_age > config_.deadline_period_s) stale_command_window_.push(at, 1.0);
    } else if (s.applied_command_seq == kNoInput && last_applied_) {
      stale_command_window_.push(at, 1.0);  // no command at all (the plant's safe action)
      if (!loop_stop_) {
        loop_stop_.emplace();
        loop_stop_->publish_ns = last_applied_->first;
        loop_stop_->t = last_applied_->second;
      }
    }
  }
  if (!controller_.index || !promises_[*controller_.index].applicable) return;
  // eta_d at the state's own sim time, from the segment in force then.
  const sim::ReferenceSegment* segment = references_.at(s.meta.sim_time);
  if (!segment || s.eta.size() != static_cast<std::size_t>(sim::kDof)) {
    ++unmatched_states_;
    return;
  }
  const sim::VectorN eta_d = segment->signal.value(s.meta.sim_time);
  double worst = 0.0;  // max_i |w_i|, as the recorder's summary (non-finite: kNonFinite)
  for (std::size_t i = 0; i < s.eta.size(); ++i) {
    const double w = std::abs(s.eta[i] - eta_d[static_cast<int>(i)]);
    worst = std::isfinite(w) ? std::max(worst, w) : std::numeric_limits<double>::infinity();
  }
  check(controller_, s.meta.sim_time, worst, s.meta.publish_ns, config_.tracking_persistence_s);
}

void Monitor::on_truth(const TruthSample& s) {
  const SettleAfter settle_after{this};
  sample_seen(kTruthTopic, s.meta);
  if (!accept_epoch(s.meta.epoch)) return;
  if (s.meta.receive_ns != 0) add_latency("truth", config::to_seconds(s.meta.receive_ns - s.meta.publish_ns), s.meta.publish_ns);
  const std::size_t slot = static_cast<std::size_t>(s.meta.seq % kRing);
  truth_delta_[slot] = s.delta;
  truth_seq_[slot] = s.meta.seq;
  if (last_truth_) {
    const double dt = s.meta.sim_time - last_truth_->meta.sim_time;
    const double d = distance(s.delta, last_truth_->delta);
    if (dt > 0 && dt <= config_.max_rate_dt_s && std::isfinite(d)) rate_window_.push(s.meta.sim_time, d / dt);
  }
  last_truth_ = s;
  truth_seen_in_epoch_ = true;
  newest_truth_seq_ = std::max(newest_truth_seq_, s.meta.seq);
  // Estimates that arrived before their truth.
  std::vector<EstimateSample> still;
  for (auto& e : pending_estimates_) {
    if (e.meta.state_seq == s.meta.seq) {
      check_estimate(e, s.delta);
    } else if (e.meta.state_seq < s.meta.seq) {
      ++unmatched_estimates_;  // its truth was lost (best-effort) or overwritten
    } else {
      still.push_back(std::move(e));
    }
  }
  pending_estimates_.swap(still);
}

void Monitor::check_estimate(const EstimateSample& e, const std::vector<double>& delta) {
  if (!observer_.index) return;
  const double err = distance(delta, e.delta_hat);
  if (delta.size() != e.delta_hat.size() || delta.empty()) {
    ++unmatched_estimates_;
    return;
  }
  Promise& p = promises_[*observer_.index];
  p.source = "truth";  // (an estimate that came before the epoch's first truth used S)
  check(observer_, e.meta.sim_time, err, e.meta.publish_ns, config_.observer_persistence_s);
}

void Monitor::on_estimate(const EstimateSample& s) {
  const SettleAfter settle_after{this};
  sample_seen(kEstimateTopic, s.meta);
  if (!accept_epoch(s.meta.epoch)) return;
  if (s.meta.receive_ns != 0) add_latency("estimate", config::to_seconds(s.meta.receive_ns - s.meta.publish_ns), s.meta.publish_ns);
  state_link("state_to_estimate", s.meta.state_seq, s.meta.publish_ns);
  observer_writer_ = s.meta.source_id;
  if (!observer_.index) return;
  if (!truth_seen_in_epoch_) {
    // No truth topic (a real aircraft): the observer's own residual S.
    Promise& p = promises_[*observer_.index];
    if (p.source.empty()) p.source = "S";
    check(observer_, s.meta.sim_time, norm(s.s), s.meta.publish_ns, config_.observer_persistence_s);
    return;
  }
  if (s.meta.state_seq == kNoInput) {
    ++unmatched_estimates_;
    return;
  }
  const std::size_t slot = static_cast<std::size_t>(s.meta.state_seq % kRing);
  if (truth_seq_[slot] == s.meta.state_seq) {
    check_estimate(s, truth_delta_[slot]);
  } else if (s.meta.state_seq > newest_truth_seq_ && pending_estimates_.size() < kMaxPending) {
    pending_estimates_.push_back(s);
  } else {
    ++unmatched_estimates_;
  }
}

void Monitor::on_reference(const ReferenceSample& s) {
  const SettleAfter settle_after{this};
  sample_seen(kReferenceTopic, s.meta);
  // No epoch check: a segment is in sim time, and every epoch's sim time starts at 0.
  references_.add(s.segment);
}

void Monitor::on_command(const CommandSample& s) {
  const SettleAfter settle_after{this};
  sample_seen(kCommandTopic, s.meta);
  if (!accept_epoch(s.meta.epoch)) return;
  if (s.meta.receive_ns != 0) add_latency("command", config::to_seconds(s.meta.receive_ns - s.meta.publish_ns), s.meta.publish_ns);
  state_link("state_to_command", s.meta.state_seq, s.meta.publish_ns);
}

void Monitor::state_link(const char* link, std::uint64_t state_seq, std::int64_t publish_ns) {
  if (state_seq == kNoInput) return;
  const std::size_t slot = static_cast<std::size_t>(state_seq % kRing);
  if (state_publish_seq_[slot] == state_seq) {
    add_latency(link, config::to_seconds(publish_ns - state_publish_ns_[slot]), publish_ns);
  } else if (pending_links_.size() < kMaxPending) {
    pending_links_.push_back({link, state_seq, publish_ns});  // it came before its state
  }
}

void Monitor::on_observer_contract(const ObserverContract& c) {
  last_wall_ns_ = std::max(last_wall_ns_, wall_of(c.meta));
  if (c.meta.state_seq == kNoInput) return;  // published before the observer armed
  if (!accept_epoch(c.meta.epoch)) return;
  const bool same = observer_contract_ && observer_.index && observer_contract_->t0 == c.t0 &&
                    observer_contract_->tc1 == c.tc1 && observer_contract_->meta.epoch == c.meta.epoch;
  observer_contract_ = c;
  if (same) return;
  close(observer_, true);
  Promise p;
  p.subject = "observer";
  p.kind = "observer";
  p.epoch = c.meta.epoch;
  p.t0 = c.t0;
  p.deadline = c.t0 + c.tc1;
  p.armed_at = c.meta.sim_time;
  p.band = config_.observer_band;
  p.tolerance = config_.observer_operational_tolerance;
  p.persistence_s = config_.observer_persistence_s;
  observer_.index = open_promise(std::move(p));
}

void Monitor::on_controller_contract(const ControllerContract& c) {
  last_wall_ns_ = std::max(last_wall_ns_, wall_of(c.meta));
  if (!c.active) return;
  if (!accept_epoch(c.meta.epoch)) return;
  const bool same = active_contract_ && controller_.index && active_contract_->controller_id == c.controller_id &&
                    active_contract_->t0 == c.t0 && active_contract_->tc2 == c.tc2 &&
                    active_contract_->tc3 == c.tc3 && active_contract_->meta.epoch == c.meta.epoch;
  active_contract_ = c;
  if (same) return;
  close(controller_, true);
  Promise p;
  p.subject = c.controller_id;
  p.epoch = c.meta.epoch;
  p.t0 = c.t0;
  p.applicable = c.tc2 + c.tc3 > 0.0;
  p.kind = p.applicable ? "pt-aftsmc" : c.law;
  p.deadline = c.t0 + c.tc2 + c.tc3;
  p.armed_at = c.meta.sim_time;
  p.band = config_.tracking_band;
  p.tolerance = config_.tracking_operational_tolerance;
  p.persistence_s = config_.tracking_persistence_s;
  if (!p.applicable) {
    p.verdict = Verdict::kNotChecked;
    p.detail = "law " + c.law + " makes no predefined-time promise";
    p.last_check_time = c.meta.sim_time;  // a record worth keeping even if re-armed at once
  }
  controller_.index = open_promise(std::move(p));
}

void Monitor::on_plant_loop(const PlantLoopReport& r) {
  last_wall_ns_ = std::max(last_wall_ns_, wall_of(r.meta));
  if (!accept_epoch(r.meta.epoch)) return;
  plant_loop_ = r;
  ++plant_loop_reports_;
  plant_loop_max_ = std::max(plant_loop_max_, r.max);
  latency_window_["plant_loop"].push(config::to_seconds(wall_of(r.meta)), r.p99);
}

// ---------------------------------------------------------------------------------------------
// Results.

const std::vector<Promise>& Monitor::finish(std::int64_t wall_ns) {
  last_wall_ns_ = std::max(last_wall_ns_, wall_ns);
  if (!finished_) {
    settle_causes(true);
    close(observer_, false);
    close(controller_, false);
    // Silences still open at the end: counted so far, cause unknown (the writer never resumed).
    for (auto& [topic, ta] : topics_) {
      if (config_.check_deadlines && is_periodic(topic) && ta.last_sample_ns != 0) {
        end_gap(ta, topic, last_wall_ns_, 0, false);
      }
    }
    finished_ = true;
  }
  return promises_;
}

bool Monitor::all_held() const {
  bool any_held = false;
  for (const auto& p : promises_) {
    if (p.verdict == Verdict::kBroken) return false;
    if (!p.applicable || p.superseded) continue;
    if (p.verdict != Verdict::kHeld) return false;
    any_held = true;
  }
  return any_held;
}

bool Monitor::none_lost() const {
  bool any = false;
  for (const auto& p : promises_) {
    if (p.level == Level::kLost) return false;
    if (p.applicable && !p.superseded && (p.level == Level::kHeld || p.level == Level::kDegraded)) any = true;
  }
  return any;
}

std::uint64_t Monitor::deadline_misses(const std::string& topic) const {
  const auto it = topics_.find(topic);
  return it == topics_.end() ? 0 : it->second.misses;
}

std::uint64_t Monitor::deadline_misses(const std::string& topic, const std::string& writer) const {
  const auto it = topics_.find(topic);
  if (it == topics_.end()) return 0;
  const auto w = it->second.writers.find(writer);
  return w == it->second.writers.end() ? 0 : w->second.misses;
}

std::uint64_t Monitor::deadline_misses(const std::string& topic, Cause cause) const {
  const auto it = topics_.find(topic);
  if (it == topics_.end()) return 0;
  if (cause == Cause::kHostTiming) return it->second.host_misses;
  if (cause == Cause::kNetwork) return it->second.network_misses;
  const auto u = unresolved_misses_.find(topic);
  return u == unresolved_misses_.end() ? 0 : u->second;
}

std::uint64_t Monitor::late_sender_misses(const std::string& topic) const {
  const auto it = topics_.find(topic);
  return it == topics_.end() ? 0 : it->second.late_sender_misses;
}

std::uint64_t Monitor::samples(const std::string& topic) const {
  const auto it = topics_.find(topic);
  return it == topics_.end() ? 0 : it->second.samples;
}

namespace {
nlohmann::json opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json Monitor::report(std::int64_t wall_ns) const {
  using nlohmann::json;
  const std::int64_t end = std::max(last_wall_ns_, wall_ns);
  json r;
  r["schema"] = "docs/monitor.md#the-report";
  r["duration_s"] = config::to_seconds(end - start_ns_);
  r["config"] = config_.to_json();
  r["verdicts"] = {
      {"paper_band_all_held", all_held()},
      {"operational_none_lost", none_lost()},
  };
  r["all_held"] = all_held();  // = verdicts.paper_band_all_held
  json misses = json::object();
  json samples = json::object();
  json last_sim = json::object();
  std::uint64_t host_total = 0, network_total = 0, unresolved_total = 0, dds_total = 0, late_total = 0;
  for (const auto& [topic, ta] : topics_) {
    samples[topic] = ta.samples;
    last_sim[topic] = ta.last_sim_time;
    if (!is_periodic(topic)) continue;
    json by_writer = json::object();
    for (const auto& [writer, wa] : ta.writers) {
      if (wa.misses > 0 || wa.late_sender_misses > 0) {
        by_writer[writer] = {{"total", wa.misses},
                             {"host_timing", wa.host_misses},
                             {"network", wa.network_misses},
                             {"late_sender", wa.late_sender_misses}};
      }
    }
    const std::uint64_t unresolved = deadline_misses(topic, Cause::kNone);
    misses[topic] = {{"total", ta.misses},
                     {"host_timing", ta.host_misses},
                     {"network", ta.network_misses},
                     {"unresolved", unresolved},
                     {"late_sender", ta.late_sender_misses},
                     {"by_writer", by_writer},
                     {"dds_deadline_events", ta.dds_events}};
    late_total += ta.late_sender_misses;
    host_total += ta.host_misses;
    network_total += ta.network_misses;
    unresolved_total += unresolved;
    dds_total += ta.dds_events;
  }
  r["deadline_misses"] = misses;
  r["deadline_miss_causes"] = {{"host_timing", host_total},
                               {"network", network_total},
                               {"unresolved", unresolved_total},
                               {"dds_deadline_events", dds_total},
                               {"late_sender", late_total},
                               {"episodes", episodes_.size() + episodes_dropped_}};
  json eps = json::array();
  for (const auto& e : episodes_) {
    eps.push_back({{"topic", e.topic},
                   {"writer", e.writer},
                   {"misses", e.misses},
                   {"arrival_gap_ms", e.arrival_gap_s * 1e3},
                   {"publish_gap_ms", e.publish_gap_s < 0 ? json(nullptr) : json(e.publish_gap_s * 1e3)},
                   {"cause", e.cause == Cause::kNone ? "unresolved" : to_string(e.cause)},
                   {"start_wall_time_s", config::to_seconds(e.start_ns)}});
  }
  r["deadline_miss_episodes"] = eps;
  json latency = json::object();
  for (const auto& [link, st] : latency_) {
    if (link == "plant_loop") continue;
    const double mx = st.max();
    latency[link] = {{"count", st.count()},
                     {"p50_ms", std::min(st.p50(), mx) * 1e3},
                     {"p99_ms", std::min(st.p99(), mx) * 1e3},
                     {"max_ms", mx * 1e3}};
  }
  // The plant's own histogram over its run: its latest report (count = reports received).
  latency["plant_loop"] = {{"count", plant_loop_reports_}, {"p50_ms", plant_loop_.p50 * 1e3},
                           {"p99_ms", plant_loop_.p99 * 1e3}, {"max_ms", plant_loop_max_ * 1e3}};
  r["latency"] = latency;
  r["latency_budget_ms"] = config_.latency_budget_s * 1e3;
  json promises = json::array();
  for (const auto& p : promises_) {
    const bool checked = p.checks_after_deadline > 0;
    const double mx = p.worst_after_deadline.value_or(0.0);
    json paper{{"band", p.band},
               {"verdict", to_string(p.verdict)},
               {"worst_after_deadline", opt(p.worst_after_deadline)},
               {"margin", opt(p.margin())},
               {"raw_p50_after_deadline", checked ? json(std::min(p.raw_after_deadline.p50(), mx)) : json(nullptr)},
               {"raw_p99_after_deadline", checked ? json(std::min(p.raw_after_deadline.p99(), mx)) : json(nullptr)},
               {"violations_after_deadline", p.violations_after_deadline},
               {"first_violation_t_s", opt(p.first_violation_t)}};
    json operational{{"tolerance", p.tolerance},
                     {"persistence_s", p.persistence_s},
                     {"worst_after_deadline", opt(p.operational_worst_after_deadline)},
                     {"lost_at_t_s", opt(p.lost_at_t)}};
    json j{{"subject", p.subject},
           {"kind", p.kind},
           {"quantity", p.kind == "observer" ? (p.source == "S" ? "||S||" : "||delta - delta_hat||") : "max_i |w_i|"},
           {"epoch", p.epoch},
           {"t0_s", p.t0},
           {"deadline_s", p.deadline},
           {"verdict", to_string(p.verdict)},
           {"level", to_string(p.level)},
           {"cause", to_string(p.cause)},
           {"paper_band", paper},
           {"operational", operational},
           {"checks_after_deadline", p.checks_after_deadline},
           {"superseded", p.superseded},
           {"detail", p.detail}};
    if (p.kind == "observer") j["source"] = p.source.empty() ? "none" : p.source;
    promises.push_back(j);
  }
  r["promises"] = promises;
  json alarms = json::array();
  json alarm_counts = json::object();
  for (const auto& a : alarms_) {
    alarms.push_back({{"alarm_id", a.alarm_id}, {"kind", to_string(a.kind)}, {"cause", to_string(a.cause)},
                      {"subject", a.subject}, {"writer", a.writer}, {"value", a.value}, {"bound", a.bound},
                      {"t_check_s", a.t_check}, {"wall_time_s", config::to_seconds(a.wall_ns)}, {"detail", a.detail}});
    alarm_counts[to_string(a.kind)] = alarm_counts.value(to_string(a.kind), 0) + 1;
  }
  r["alarms"] = alarms;
  r["alarm_counts"] = alarm_counts;
  json processes = json::object();
  for (const auto& [source, a] : configs_) {
    json p{{"fingerprint", config::fingerprint_hex(a.sample.fingerprint)}};
    if (source != plant_source_) {
      p["matches_plant"] = a.compared_with ? json(a.matches) : json(nullptr);
      json diffs = json::array();
      for (const auto& d : a.differences) diffs.push_back({{"key", d.key}, {"plant", d.ours}, {"process", d.theirs}});
      p["differences"] = diffs;
    }
    processes[source] = p;
  }
  r["configuration"] = {{"reference", plant_source_},
                        {"consistent", configuration_consistent()},
                        {"processes", processes}};
  r["start_watchdog"] = {{"timeout_s", config_.start_timeout_s},
                         {"fired", !watchdog_missing_.empty()},
                         {"checked", watchdog_fired_},
                         {"missing", watchdog_missing_},
                         {"started_late", started_late_}};
  r["samples"] = samples;
  r["last_sample_sim_time_s"] = last_sim;
  r["unmatched_estimates"] = unmatched_estimates_;
  r["unmatched_states"] = unmatched_states_;
  r["stale_epoch_samples"] = stale_epoch_samples_;
  return r;
}

}  // namespace skyarm::monitor
