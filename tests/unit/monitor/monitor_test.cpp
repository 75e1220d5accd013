// common/monitor (the guarantee monitor's DDS-free core): every rule on synthetic streams.
// A small 1 kHz "run" generator feeds states on a known trajectory, truth, estimates,
// references and commands with chosen errors, latencies, gaps and flags; each test changes one
// thing and checks the verdict, the cause, the alarm and the report.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "common/config/config_error.h"
#include "common/monitor/monitor.h"

namespace skyarm::monitor {
namespace {

constexpr std::int64_t kStart = 1'700'000'000'000'000'000LL;  // wall ns at t = 0
constexpr double kH = 0.001;
constexpr int kN = 8;

std::int64_t ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

/// eta_d(t) = [20 cos t, 20 sin t, 25, ...]: the paper's reference (fast: 20 m/s).
std::vector<double> ref_pos(double t) { return {20 * std::cos(t), 20 * std::sin(t), 25, 1, 0.5, 0.25, 1.5, 1}; }
/// The same as the reference generator sends it: one segment, in closed form (20 sin t = 20 cos(t - pi/2)).
sim::ReferenceSegment ref_segment() {
  sim::Signal::Terms terms;
  terms[0].push_back({20.0, 1.0, 0.0, 0.0});
  terms[1].push_back({20.0, 1.0, -M_PI / 2, 0.0});
  sim::VectorN c;
  c << 0, 0, 25, 1, 0.5, 0.25, 1.5, 1;
  return {0.0, sim::Signal(c, terms), 0};
}
std::vector<double> delta_of(double t, double rate) {  // ||d delta / dt|| = rate
  std::vector<double> d(kN, 0.0);
  d[0] = rate * t;
  return d;
}

/// One synthetic realtime run. Every knob is a function of the sim time t.
struct SyntheticRun {
  MonitorConfig cfg;
  std::function<double(double)> tracking_error = [](double) { return 1e-3; };  // added to x
  std::function<double(double)> observer_error = [](double) { return 1e-3; };  // added to delta_hat[1]
  std::function<double(double)> state_latency = [](double) { return 0.0005; }; // s, plant -> monitor
  std::function<double(double)> command_delay = [](double) { return 0.0004; }; // s, state -> command published
  std::function<double(double)> command_age = [](double) { return 0.0012; };   // s, applied_command_age
  std::function<double(double)> command_latency = [](double) { return 0.0003; }; // s, controller -> monitor
  std::function<bool(double)> command_applied = [](double) { return true; };     // false: the plant's safe action
  std::function<bool(double)> saturated = [](double) { return false; };
  std::function<bool(double)> estimate_silent = [](double) { return false; };
  double disturbance_rate = 1.0;
  double sigma = 2.0;
  double tc1 = 1.0, tc2 = 1.5, tc3 = 0.5;  // deadlines: observer 1 s, controller 2 s
  std::uint32_t epoch = 0;
  std::string controller = "controller/pt-aftsmc";
  std::string law = "pt-aftsmc";
  double controller_t0 = 0.0;
  double observer_t0 = 0.0;
  bool truth = true;
  std::uint64_t seq0 = 0;         // first state seq (a second epoch restarts at 0)
  // The receiver stalls over [stall_from, stall_to) of sim time: everything published then
  // arrives at stall_to (a delay on arrival only), and the monitor does not tick meanwhile.
  double stall_from = -1.0, stall_to = -1.0;
  // As a recording is re-checked: no tick of its own, one at each step's last arrival.
  bool offline = false;
  // As the monitor process runs: a tick whenever Monitor::next_due_ns() falls due before the
  // next arrival, and none in between (instead of one every millisecond).
  bool by_due = false;

  /// Feeds every sample in [from, to] in the order of its receive time (ties: the order a
  /// step produces them), as a receiver would.
  void feed(Monitor& m, double from, double to) const {
    struct Event {
      std::int64_t at;
      std::size_t order;
      std::function<void()> apply;
    };
    std::vector<Event> events;
    auto at = [&](std::int64_t when, std::function<void()> fn) { events.push_back({when, events.size(), std::move(fn)}); };
    std::uint64_t estimate_seq = seq0;  // the observer numbers what it publishes
    ObserverContract oc;
    oc.meta.epoch = epoch;
    oc.meta.state_seq = seq0;
    oc.meta.sim_time = from;
    oc.meta.publish_ns = kStart + ns(from);
    oc.tc1 = tc1;
    oc.t0 = observer_t0;
    oc.sigma = sigma;
    at(oc.meta.publish_ns, [&m, oc] { m.on_observer_contract(oc); });
    ReferenceSample r;  // the reference generator's one segment
    r.meta.publish_ns = kStart + ns(from);
    r.meta.receive_ns = r.meta.publish_ns;
    r.meta.source_id = "reference";
    r.segment = ref_segment();
    at(r.meta.receive_ns, [&m, r] { m.on_reference(r); });
    const int steps = static_cast<int>(std::llround((to - from) / kH));
    for (int i = 0; i <= steps; ++i) {
      const double t = from + i * kH;
      const std::uint64_t k = seq0 + static_cast<std::uint64_t>(i);
      const std::int64_t pub = kStart + ns(t);
      auto meta = [&](const char* src, std::uint64_t state_seq, double lat) {
        Meta x;
        x.seq = k;
        x.epoch = epoch;
        x.sim_time = t;
        x.publish_ns = pub;
        x.receive_ns = pub + ns(lat);
        if (t >= stall_from && t < stall_to) x.receive_ns = kStart + ns(stall_to) + ns(lat);
        x.source_id = src;
        x.state_seq = state_seq;
        return x;
      };
      ControllerContract cc;
      cc.meta = meta(controller.c_str(), k, 0.0002);
      cc.controller_id = controller;
      cc.law = law;
      cc.active = true;
      cc.tc2 = law == "pt-aftsmc" ? tc2 : 0.0;
      cc.tc3 = law == "pt-aftsmc" ? tc3 : 0.0;
      cc.t0 = controller_t0;
      at(cc.meta.receive_ns, [&m, cc] { m.on_controller_contract(cc); });

      if (truth) {
        TruthSample ts;
        ts.meta = meta("plant", k, state_latency(t));
        ts.delta = delta_of(t, disturbance_rate);
        at(ts.meta.receive_ns, [&m, ts] { m.on_truth(ts); });
      }
      StateSample s;
      s.meta = meta("plant", k, state_latency(t));
      s.eta = ref_pos(t);
      s.eta[0] += tracking_error(t);
      s.saturated = saturated(t);
      const bool applied = k != seq0 && command_applied(t);
      s.applied_command_seq = applied ? k - 1 : kNoInput;
      s.applied_command_age = applied ? command_age(t) : 0.0;
      at(s.meta.receive_ns, [&m, s] { m.on_state(s); });

      if (!estimate_silent(t)) {
        EstimateSample e;
        e.meta = meta("observer", k, 0.0004);
        e.meta.seq = estimate_seq++;
        e.meta.publish_ns = pub + ns(0.0002);
        e.delta_hat = delta_of(t, disturbance_rate);
        e.delta_hat[1] += observer_error(t);
        e.s.assign(kN, 0.0);
        e.s[1] = -observer_error(t);
        at(e.meta.receive_ns, [&m, e] { m.on_estimate(e); });
      }
      CommandSample c;
      c.meta = meta(controller.c_str(), k, 0.0);
      c.meta.publish_ns = pub + ns(command_delay(t));
      c.meta.receive_ns = std::max(c.meta.receive_ns, c.meta.publish_ns + ns(command_latency(t)));
      c.controller_id = controller;
      at(c.meta.receive_ns, [&m, c] { m.on_command(c); });
      if (by_due) {
        // ticks come from the due times below
      } else if (offline) {
        const std::int64_t when = c.meta.receive_ns;
        at(when, [&m, when] { m.tick(when); });
      } else if (!(t >= stall_from && t < stall_to)) {
        const std::int64_t when = pub + ns(0.0006);
        at(when, [&m, when] { m.tick(when); });
      }
    }
    std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.at < b.at; });
    for (const auto& e : events) {
      for (int n = 0; by_due && m.next_due_ns() <= e.at; ++n) {
        if (n > 1000) {
          ADD_FAILURE() << "next_due_ns() does not advance past " << m.next_due_ns() - kStart << " ns";
          return;
        }
        m.tick(m.next_due_ns());
      }
      e.apply();
    }
  }
  Monitor make() const { return Monitor(cfg, kStart); }
};

const Promise* find(const std::vector<Promise>& ps, const std::string& kind, std::size_t nth = 0) {
  for (const auto& p : ps) {
    if (p.kind == kind && nth-- == 0) return &p;
  }
  return nullptr;
}

std::size_t count_alarms(const Monitor& m, AlarmKind kind) {
  std::size_t n = 0;
  for (const auto& a : m.alarms()) n += a.kind == kind;
  return n;
}

TEST(MonitorPromises, HealthyRunHoldsBothPromisesWithTheirMargins) {
  SyntheticRun run;
  Monitor m = run.make();
  run.feed(m, 0.0, 3.0);
  const auto& ps = m.finish(kStart + ns(3.01));
  ASSERT_EQ(ps.size(), 2u);
  const Promise* obs = find(ps, "observer");
  const Promise* pt = find(ps, "pt-aftsmc");
  ASSERT_TRUE(obs && pt);
  EXPECT_EQ(obs->verdict, Verdict::kHeld);
  EXPECT_EQ(obs->source, "truth");
  EXPECT_DOUBLE_EQ(obs->deadline, 1.0);
  EXPECT_NEAR(*obs->worst_after_deadline, 1e-3, 1e-9);
  EXPECT_NEAR(*obs->margin(), run.cfg.observer_band - 1e-3, 1e-9);
  EXPECT_DOUBLE_EQ(obs->band, 0.01);
  EXPECT_EQ(obs->level, Level::kHeld);
  EXPECT_EQ(pt->verdict, Verdict::kHeld);
  EXPECT_EQ(pt->subject, "controller/pt-aftsmc");
  EXPECT_DOUBLE_EQ(pt->deadline, 2.0);
  // The reference is 0.5 ms behind the state on a 20 m/s trajectory (1 cm off if used as is):
  // carried to the state's time by its derivatives, only the injected 1e-3 remains.
  EXPECT_NEAR(*pt->worst_after_deadline, 1e-3, 1e-6);
  EXPECT_TRUE(m.all_held());
  EXPECT_TRUE(m.none_lost());
  EXPECT_EQ(count_alarms(m, AlarmKind::kPromiseBroken), 0u);
  EXPECT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 0u);
}

TEST(MonitorPromises, OverThePapersBandButWithinTheOperationalToleranceIsBrokenAndDegraded) {
  // 0.03 after t = 2.2 s: three times the paper's band, within the operational 0.1. The
  // recorder's strict verdict is VIOLATED, so the monitor's verdict must be broken too; the
  // second level says the loop is degraded, not lost. The alarm comes with the first violation.
  SyntheticRun run;
  run.tracking_error = [](double t) { return t > 2.2 ? 0.03 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 3.0);
  const Promise* pt = find(m.finish(kStart + ns(3.01)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->verdict, Verdict::kBroken);
  EXPECT_EQ(pt->level, Level::kDegraded);
  ASSERT_TRUE(pt->first_violation_t.has_value());
  EXPECT_NEAR(*pt->first_violation_t, 2.201, 1e-6);
  EXPECT_NEAR(*pt->worst_after_deadline, 0.03, 1e-6);
  EXPECT_FALSE(pt->lost_at_t.has_value());
  EXPECT_FALSE(m.all_held());
  EXPECT_TRUE(m.none_lost());
  ASSERT_EQ(count_alarms(m, AlarmKind::kPromiseBroken), 1u);
  for (const auto& a : m.alarms()) {
    if (a.kind != AlarmKind::kPromiseBroken) continue;
    EXPECT_NEAR(a.t_check, 2.201, 1e-6);  // within 0.1 s of the first violation: at it
    EXPECT_DOUBLE_EQ(a.bound, 0.01);
  }
  const auto j = m.report(kStart + ns(3.01));
  EXPECT_EQ(j["verdicts"]["paper_band_all_held"], false);
  EXPECT_EQ(j["verdicts"]["operational_none_lost"], true);
}

TEST(MonitorPromises, TheBandsAreTheConfiguredOnes) {
  SyntheticRun run;
  run.tracking_error = [](double t) { return t > 2.2 ? 0.03 : 1e-3; };
  run.cfg.tracking_band = 0.05;   // a scenario with wider bands
  run.cfg.observer_band = 5e-4;   // narrower than the observer's 1e-3 error
  Monitor m = run.make();
  run.feed(m, 0.0, 3.0);
  const auto& ps = m.finish(kStart + ns(3.01));
  EXPECT_DOUBLE_EQ(find(ps, "pt-aftsmc")->band, 0.05);
  EXPECT_EQ(find(ps, "pt-aftsmc")->verdict, Verdict::kHeld);
  EXPECT_DOUBLE_EQ(find(ps, "observer")->band, 5e-4);
  EXPECT_EQ(find(ps, "observer")->verdict, Verdict::kBroken);
}

TEST(MonitorPromises, ObserverErrorIsMatchedBySequenceNotByArrival) {
  // Truth k+1 and k+2 arrive before the estimate of state k: comparing with the newest truth
  // would read the disturbance's motion (rate 50 over 2 ms = 0.1) as estimation error.
  MonitorConfig cfg;
  Monitor m(cfg, kStart);
  ObserverContract oc;
  oc.meta.state_seq = 0;
  oc.tc1 = 0.0;
  oc.sigma = 100;
  m.on_observer_contract(oc);
  for (std::uint64_t k = 0; k < 100; ++k) {
    const double t = static_cast<double>(k) * kH;
    TruthSample ts;
    ts.meta.seq = k;
    ts.meta.sim_time = t;
    ts.meta.publish_ns = kStart + ns(t);
    ts.delta = delta_of(t, 50.0);
    m.on_truth(ts);
    if (k >= 2) {
      EstimateSample e;
      e.meta.seq = k - 2;
      e.meta.state_seq = k - 2;
      e.meta.sim_time = t - 2 * kH;
      e.meta.publish_ns = kStart + ns(t);
      e.delta_hat = delta_of(t - 2 * kH, 50.0);
      e.s.assign(kN, 0.0);
      m.on_estimate(e);
    }
  }
  // An estimate that arrives BEFORE its truth waits for it.
  EstimateSample early;
  early.meta.state_seq = 100;
  early.meta.sim_time = 0.1;
  early.meta.publish_ns = kStart + ns(0.1);
  early.delta_hat = delta_of(0.1, 50.0);
  m.on_estimate(early);
  TruthSample late;
  late.meta.seq = 100;
  late.meta.sim_time = 0.1;
  late.meta.publish_ns = kStart + ns(0.1);
  late.delta = delta_of(0.1, 50.0);
  late.delta[2] = 0.5;  // this truth makes the early estimate 0.5 off
  m.on_truth(late);
  const auto& ps = m.finish(kStart + ns(0.2));
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_EQ(ps[0].checks_after_deadline, 99u);  // 98 matched in order + the early one
  EXPECT_NEAR(*ps[0].worst_after_deadline, 0.5, 1e-12);
  EXPECT_EQ(ps[0].verdict, Verdict::kBroken);
  EXPECT_EQ(m.unmatched_estimates(), 0u);
}

TEST(MonitorPromises, WithoutTheTruthTopicTheObserversOwnResidualIsChecked) {
  SyntheticRun run;
  run.truth = false;
  run.observer_error = [](double t) { return t > 1.5 ? 0.05 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.0);
  const Promise* obs = find(m.finish(kStart + ns(2.1)), "observer");
  ASSERT_TRUE(obs);
  EXPECT_EQ(obs->source, "S");
  EXPECT_EQ(obs->verdict, Verdict::kBroken);
  EXPECT_NEAR(*obs->worst_after_deadline, 0.05, 1e-9);
}

TEST(MonitorCauses, LatencyOverTheBudgetIsTheCause) {
  // The controller publishes 30 ms after the state it answers: the loop's own latency.
  SyntheticRun run;
  run.command_delay = [](double t) { return t > 1.6 ? 0.030 : 0.0004; };
  run.tracking_error = [](double t) { return t > 1.7 ? 0.5 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.5);
  const Promise* pt = find(m.finish(kStart + ns(2.6)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->verdict, Verdict::kBroken);
  EXPECT_EQ(pt->cause, Cause::kLatency);
  EXPECT_NE(pt->detail.find("state_to_command latency"), std::string::npos) << pt->detail;
  // Two alarms: over the band (the verdict) and over the operational tolerance (lost).
  ASSERT_EQ(count_alarms(m, AlarmKind::kPromiseBroken), 2u);
  std::vector<double> bounds;
  for (const auto& a : m.alarms()) {
    if (a.kind != AlarmKind::kPromiseBroken) continue;
    EXPECT_EQ(a.cause, Cause::kLatency);
    EXPECT_EQ(a.subject, "controller/pt-aftsmc");
    bounds.push_back(a.bound);
    EXPECT_NEAR(a.t_check, 2.0, 1e-9);  // the first check after the deadline was already out
  }
  EXPECT_EQ(bounds, (std::vector<double>{run.cfg.tracking_band, run.cfg.tracking_operational_tolerance}));
  EXPECT_EQ(pt->level, Level::kLost);
  EXPECT_FALSE(m.all_held());
}

TEST(MonitorCauses, TheCommandsAgeAtThePlantOverTheBudgetIsLatency) {
  // Commands 4 ms old when the plant applies them (within the 5 ms deadline, so not stale):
  // less one control period that is 3 ms of loop delay, over the 2 ms budget.
  SyntheticRun run;
  run.command_age = [](double t) { return t > 1.6 ? 0.004 : 0.0012; };
  run.tracking_error = [](double t) { return t > 1.7 ? 0.5 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.2);
  const Promise* pt = find(m.finish(kStart + ns(2.3)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->cause, Cause::kLatency);
  EXPECT_NE(pt->detail.find("loop latency"), std::string::npos) << pt->detail;
  EXPECT_NEAR(m.report(kStart + ns(2.3))["latency"]["loop"]["max_ms"].get<double>(), 4.0, 0.05);
}

TEST(MonitorCauses, ALoopThatStoppedIsExplainedByWhatHappenedWhenItStopped) {
  // 30 ms of controller latency over [0.1, 0.3) s; from 0.3 s the plant applies no command (its
  // safe action) though the controller publishes on time again, and the states drift off. The
  // check at the deadline (2 s) is 1.7 s later, beyond every window: the cause is the one of the
  // window that ended at the plant's last applied command, decided when the loop stopped.
  SyntheticRun run;
  run.command_delay = [](double t) { return t >= 0.1 && t < 0.3 ? 0.030 : 0.0004; };
  run.command_applied = [](double t) { return t < 0.3; };
  run.tracking_error = [](double t) { return t > 0.3 ? 0.5 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.2);
  const Promise* pt = find(m.finish(kStart + ns(2.3)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->cause, Cause::kLatency) << pt->detail;
  EXPECT_NE(pt->detail.find("the plant has applied no command since t = 0.299 s"), std::string::npos) << pt->detail;
}

TEST(MonitorCauses, TheMonitorsOwnArrivalLatencyIsNotTheLoopsCause) {
  // The states reach the monitor 30 ms late; the loop itself is on time.
  SyntheticRun run;
  run.state_latency = [](double t) { return t > 1.6 ? 0.030 : 0.0005; };
  run.tracking_error = [](double t) { return t > 2.1 ? 0.5 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.5);
  const Promise* pt = find(m.finish(kStart + ns(2.6)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->cause, Cause::kOther) << pt->detail;
  EXPECT_GT(m.report(kStart + ns(2.6))["latency"]["state"]["max_ms"].get<double>(), 29.0);  // reported, still
}

TEST(MonitorCauses, ALateSenderInTheWindowIsHostTiming) {
  SyntheticRun run;
  run.observer_error = [](double t) { return t > 1.2 ? 0.2 : 1e-3; };
  run.estimate_silent = [](double t) { return t > 1.1005 && t < 1.1175; };  // the observer did not publish
  Monitor m = run.make();
  run.feed(m, 0.0, 1.5);
  const Promise* obs = find(m.finish(kStart + ns(1.6)), "observer");
  ASSERT_TRUE(obs);
  EXPECT_EQ(obs->verdict, Verdict::kBroken);
  EXPECT_EQ(obs->cause, Cause::kHostTiming);
  EXPECT_NE(obs->detail.find("in a sender's own publish times"), std::string::npos) << obs->detail;
  EXPECT_EQ(m.deadline_misses(kEstimateTopic, Cause::kHostTiming), 3u);  // a 17 ms gap
  EXPECT_EQ(m.deadline_misses(kEstimateTopic, Cause::kNetwork), 0u);
  EXPECT_EQ(m.late_sender_misses(kEstimateTopic), 3u);
  EXPECT_EQ(m.late_sender_misses(kStateTopic), 0u);
}

TEST(MonitorCauses, AStaleCommandAtThePlantWithEverySenderOnTimeIsNetwork) {
  // The plant applied 12 ms old commands for 12 steps; every writer published on time.
  SyntheticRun run;
  run.observer_error = [](double t) { return t > 1.2 ? 0.2 : 1e-3; };
  run.command_age = [](double t) { return t >= 1.1 && t < 1.112 ? 0.012 : 0.0012; };
  Monitor m = run.make();
  run.feed(m, 0.0, 1.5);
  const Promise* obs = find(m.finish(kStart + ns(1.6)), "observer");
  ASSERT_TRUE(obs);
  EXPECT_EQ(obs->cause, Cause::kNetwork);
  EXPECT_NE(obs->detail.find("the plant applied a command older than the deadline"), std::string::npos) << obs->detail;
}

TEST(MonitorCauses, ADelayOnArrivalAtTheMonitorAloneIsCountedButIsNotTheCause) {
  // Everything published in [1.100, 1.112) s arrives at 1.112 s: the senders were on time, the
  // plant applied fresh commands; only this receiver waited.
  SyntheticRun run;
  run.observer_error = [](double t) { return t > 1.2 ? 0.2 : 1e-3; };
  run.stall_from = 1.1;
  run.stall_to = 1.112;
  Monitor m = run.make();
  run.feed(m, 0.0, 1.5);
  const Promise* obs = find(m.finish(kStart + ns(1.6)), "observer");
  ASSERT_TRUE(obs);
  EXPECT_EQ(obs->cause, Cause::kOther) << obs->detail;
  for (const char* topic : {kStateTopic, kEstimateTopic, kCommandTopic, kTruthTopic}) {
    EXPECT_EQ(m.deadline_misses(topic), 2u) << topic;  // a 12 ms gap on arrival
    EXPECT_EQ(m.deadline_misses(topic, Cause::kNetwork), 2u) << topic;
    EXPECT_EQ(m.deadline_misses(topic, Cause::kHostTiming), 0u) << topic;
    EXPECT_EQ(m.late_sender_misses(topic), 0u) << topic;
  }
  const auto j = m.report(kStart + ns(1.6));
  EXPECT_EQ(j["deadline_miss_causes"]["network"], 8);  // four periodic topics
  EXPECT_EQ(j["deadline_miss_causes"]["host_timing"], 0);
  EXPECT_EQ(j["deadline_miss_causes"]["late_sender"], 0);
  for (const auto& a : m.alarms()) {
    if (a.kind == AlarmKind::kDeadlineMiss) {
      EXPECT_EQ(a.cause, Cause::kNetwork) << a.detail;
      EXPECT_GT(a.value, run.cfg.deadline_period_s) << a.detail;  // the gap it reports is over the deadline
    }
  }
}

TEST(MonitorCauses, TheCauseIsTheSameWhicheverWayTheSamplesArrive) {
  // The controller fell silent for 11 ms just before the tracking error left the band. One
  // receiver gets its commands at once, another 25 ms late (after the states that broke the
  // band): both wait for the commands published before the check, and name the same cause.
  SyntheticRun prompt;
  prompt.tracking_error = [](double t) { return t > 2.1 ? 0.3 : 1e-3; };
  prompt.command_delay = [](double t) { return t >= 2.09 && t < 2.1 ? 2.1004 - t : 0.0004; };
  SyntheticRun late = prompt;
  late.command_latency = [](double t) { return t >= 2.08 ? 0.025 : 0.0003; };
  std::vector<std::string> causes;
  for (const SyntheticRun* run : {&prompt, &late}) {
    Monitor m = run->make();
    run->feed(m, 0.0, 2.3);
    const Promise* pt = find(m.finish(kStart + ns(2.4)), "pt-aftsmc");
    ASSERT_TRUE(pt);
    causes.push_back(to_string(pt->cause));
    EXPECT_EQ(m.late_sender_misses(kCommandTopic), 2u);
    for (const auto& a : m.alarms()) {
      if (a.kind != AlarmKind::kPromiseBroken) continue;
      EXPECT_EQ(a.cause, pt->cause);
      EXPECT_LE(a.wall_ns, kStart + ns(2.101 + 0.1)) << "raised within 0.1 s of the first violation";
    }
  }
  EXPECT_EQ(causes, (std::vector<std::string>{"host_timing", "host_timing"}));
}

TEST(MonitorCauses, ADisturbanceFasterThanSigmaIsTheCause) {
  SyntheticRun run;
  run.disturbance_rate = 5.0;  // > sigma = 2
  run.observer_error = [](double t) { return t > 1.2 ? 0.2 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 1.5);
  const Promise* obs = find(m.finish(kStart + ns(1.6)), "observer");
  ASSERT_TRUE(obs);
  EXPECT_EQ(obs->verdict, Verdict::kBroken);
  EXPECT_EQ(obs->cause, Cause::kDisturbanceRate);
}

TEST(MonitorCauses, SaturationIsTheCause) {
  SyntheticRun run;
  run.saturated = [](double t) { return t > 1.8; };
  run.tracking_error = [](double t) { return t > 1.9 ? 0.3 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.2);
  const Promise* pt = find(m.finish(kStart + ns(2.3)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->verdict, Verdict::kBroken);
  EXPECT_EQ(pt->cause, Cause::kSaturation);
}

TEST(MonitorCauses, NothingElseExplainsItIsOther) {
  SyntheticRun run;
  run.tracking_error = [](double t) { return t > 2.1 ? 0.3 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.3);
  const Promise* pt = find(m.finish(kStart + ns(2.4)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->verdict, Verdict::kBroken);
  EXPECT_EQ(pt->cause, Cause::kOther);
  EXPECT_NEAR(pt->worst_after_deadline.value(), 0.3, 1e-6);
  EXPECT_LT(pt->margin().value(), 0.0);
}

TEST(MonitorPromises, ADivergedLoopOrASilentObserverAfterTheDeadlineIsBroken) {
  SyntheticRun run;
  run.tracking_error = [](double t) { return t > 1.0 ? std::nan("") : 1e-3; };  // the plant blew up
  run.estimate_silent = [](double t) { return t > 0.9; };                       // the observer stopped
  Monitor m = run.make();
  run.feed(m, 0.0, 2.5);
  const auto& ps = m.finish(kStart + ns(2.6));
  const Promise* pt = find(ps, "pt-aftsmc");
  EXPECT_EQ(pt->verdict, Verdict::kBroken);
  EXPECT_EQ(*pt->worst_after_deadline, kNonFinite);
  const Promise* obs = find(ps, "observer");
  EXPECT_EQ(obs->verdict, Verdict::kBroken);
  EXPECT_EQ(obs->checks_after_deadline, 0u);
  EXPECT_NE(obs->detail.find("no matched estimate after the deadline"), std::string::npos) << obs->detail;
  EXPECT_EQ(count_alarms(m, AlarmKind::kPromiseBroken), 3u);  // pt: band and lost; observer: silent
  EXPECT_NO_THROW((void)m.report(kStart + ns(2.6)).dump());
}

TEST(MonitorPromises, ARunEndingBeforeTheDeadlineIsPending) {
  SyntheticRun run;
  Monitor m = run.make();
  run.feed(m, 0.0, 1.5);  // observer deadline 1 s passed, controller's 2 s not
  const auto& ps = m.finish(kStart + ns(1.6));
  EXPECT_EQ(find(ps, "observer")->verdict, Verdict::kHeld);
  const Promise* pt = find(ps, "pt-aftsmc");
  EXPECT_EQ(pt->verdict, Verdict::kPending);
  EXPECT_FALSE(pt->worst_after_deadline.has_value());
  EXPECT_FALSE(pt->margin().has_value());
  EXPECT_FALSE(m.all_held());
}

TEST(MonitorPromises, PersistenceIgnoresASpikeButNotASustainedViolation) {
  SyntheticRun run;
  run.cfg.tracking_persistence_s = 0.02;
  run.tracking_error = [](double t) { return (t > 2.1 && t < 2.11) ? 0.3 : 1e-3; };  // 10 ms spike
  Monitor m = run.make();
  run.feed(m, 0.0, 2.5);
  const Promise* pt = find(m.finish(kStart + ns(2.6)), "pt-aftsmc");
  EXPECT_EQ(pt->verdict, Verdict::kBroken);  // the paper's band is checked raw
  EXPECT_EQ(pt->level, Level::kDegraded);    // the operational level ignores the spike
  EXPECT_NEAR(*pt->worst_after_deadline, 0.3, 1e-6);
  EXPECT_LT(*pt->operational_worst_after_deadline, 2e-3);

  run.tracking_error = [](double t) { return (t > 2.1 && t < 2.15) ? 0.3 : 1e-3; };  // 50 ms
  Monitor m2 = run.make();
  run.feed(m2, 0.0, 2.5);
  EXPECT_EQ(find(m2.finish(kStart + ns(2.6)), "pt-aftsmc")->level, Level::kLost);
}

TEST(MonitorRearm, AnEpochChangeClosesThePromisesAndArmsNewOnes) {
  SyntheticRun run;
  run.tracking_error = [](double t) { return t > 2.0 ? 0.3 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.2);  // epoch 0: controller promise broken
  SyntheticRun second = run;
  second.epoch = 1;
  second.seq0 = 0;
  second.tracking_error = [](double) { return 1e-3; };
  second.controller_t0 = 2.3;
  second.observer_t0 = 2.3;
  // Epoch 1 restarts sim time at 2.3 (the plant's reset), sequence numbers at 0.
  second.feed(m, 2.3, 5.0);
  const auto& ps = m.finish(kStart + ns(5.1));
  ASSERT_EQ(ps.size(), 4u);
  const Promise* pt0 = find(ps, "pt-aftsmc", 0);
  const Promise* pt1 = find(ps, "pt-aftsmc", 1);
  EXPECT_EQ(pt0->epoch, 0u);
  EXPECT_EQ(pt0->verdict, Verdict::kBroken);
  EXPECT_TRUE(pt0->superseded);
  EXPECT_EQ(pt1->epoch, 1u);
  EXPECT_DOUBLE_EQ(pt1->deadline, 2.3 + 2.0);
  EXPECT_EQ(pt1->verdict, Verdict::kHeld);
  EXPECT_EQ(find(ps, "observer", 1)->verdict, Verdict::kHeld);
  EXPECT_FALSE(m.all_held());  // epoch 0's broken promise stays in the record

  // Samples of the old epoch arriving late are ignored.
  EXPECT_EQ(m.report(kStart + ns(5.1))["stale_epoch_samples"], 0);
}

TEST(MonitorRearm, AControllerSwitchOrANewT0ArmsANewPromise) {
  SyntheticRun run;
  Monitor m = run.make();
  run.feed(m, 0.0, 2.5);
  SyntheticRun b = run;
  b.controller = "controller/b";
  b.controller_t0 = 2.5;  // the new owner re-armed its contract when it took over
  b.tracking_error = [](double t) { return t > 4.2 ? 0.3 : 1e-3; };
  b.feed(m, 2.501, 4.4);
  SyntheticRun c = b;
  c.controller_t0 = 4.4;  // same controller, contract re-armed
  c.tracking_error = [](double) { return 1e-3; };
  c.feed(m, 4.401, 4.6);
  const auto& ps = m.finish(kStart + ns(4.7));
  const Promise* a = find(ps, "pt-aftsmc", 0);
  const Promise* pb = find(ps, "pt-aftsmc", 1);
  const Promise* pc = find(ps, "pt-aftsmc", 2);
  ASSERT_TRUE(a && pb && pc);
  EXPECT_EQ(a->subject, "controller/pt-aftsmc");
  EXPECT_EQ(a->verdict, Verdict::kHeld);
  EXPECT_TRUE(a->superseded);
  EXPECT_EQ(pb->subject, "controller/b");
  EXPECT_DOUBLE_EQ(pb->deadline, 4.5);
  EXPECT_EQ(pb->verdict, Verdict::kPending);  // re-armed before its deadline: the spike never counted
  EXPECT_TRUE(pb->superseded);
  EXPECT_EQ(pc->verdict, Verdict::kPending);
  EXPECT_FALSE(pc->superseded);
}

TEST(MonitorRearm, AReArmRightAfterArmingReplacesTheRecordInsteadOfLeavingAPendingOne) {
  // The controller arms at its first state (t0 = 0) and re-arms when the plant first applies
  // its command (t0 = 0.001): start-up churn, one promise.
  SyntheticRun run;
  Monitor m = run.make();
  run.feed(m, 0.0, 0.002);
  SyntheticRun again = run;
  again.controller_t0 = 0.001;
  again.feed(m, 0.003, 2.5);
  const auto& ps = m.finish(kStart + ns(2.6));
  ASSERT_EQ(ps.size(), 2u);
  const Promise* pt = find(ps, "pt-aftsmc");
  EXPECT_DOUBLE_EQ(pt->t0, 0.001);
  EXPECT_EQ(pt->verdict, Verdict::kHeld);
  EXPECT_TRUE(m.all_held());
}

TEST(MonitorPromises, ALawWithoutAPredefinedTimePromiseIsNotChecked) {
  SyntheticRun run;
  run.law = "aftsmc";
  run.controller = "controller/aftsmc";
  run.tracking_error = [](double) { return 1.0; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.5);
  const auto& ps = m.finish(kStart + ns(2.6));
  const Promise* c = find(ps, "aftsmc");
  ASSERT_TRUE(c);
  EXPECT_EQ(c->verdict, Verdict::kNotChecked);
  EXPECT_FALSE(c->applicable);
  EXPECT_TRUE(m.all_held());  // the observer held; the AFTSMC promises nothing
}

TEST(MonitorDeadlines, MissesAreCountedPerTopicAndWriterWithOneAlarmPerEpisode) {
  SyntheticRun run;
  run.estimate_silent = [](double t) { return t > 0.5005 && t < 0.5275; };  // 28 ms without estimates
  Monitor m = run.make();
  run.feed(m, 0.0, 0.512);
  // Silent since the estimate received at 0.5004: the alarm is up once 5 ms passed.
  ASSERT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 1u);
  EXPECT_EQ(m.deadline_misses(kEstimateTopic), 2u);  // 0.5004 .. 0.5126: 12.2 ms
  // DDS's callback is a hint: counted for comparison, not as misses.
  m.record_deadline_missed(kEstimateTopic, 7);
  run.feed(m, 0.513, 0.6);  // estimates return at 0.528; 50 ms later the alarm clears
  EXPECT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 1u);  // one episode
  EXPECT_EQ(m.deadline_misses(kEstimateTopic), 5u);          // 0.5004 .. 0.5284: 28 ms
  EXPECT_EQ(m.deadline_misses(kEstimateTopic, "observer"), 5u);
  EXPECT_EQ(m.deadline_misses(kEstimateTopic, Cause::kHostTiming), 5u);  // it did not publish
  EXPECT_EQ(m.deadline_misses(kStateTopic), 0u);
  std::uint64_t raised_id = 99, cleared_id = 98;
  for (const auto& a : m.alarms()) {
    if (a.kind == AlarmKind::kDeadlineMiss) {
      raised_id = a.alarm_id;
      EXPECT_EQ(a.subject, kEstimateTopic);
      EXPECT_EQ(a.writer, "observer");
      EXPECT_EQ(a.cause, Cause::kHostTiming);  // decided when the estimates resumed
      EXPECT_GE(a.wall_ns, kStart + ns(0.5054));
      EXPECT_LE(a.wall_ns, kStart + ns(0.5067));  // within a tick of the deadline
      EXPECT_GT(a.value, run.cfg.deadline_period_s);
    }
    if (a.kind == AlarmKind::kCleared) {
      cleared_id = a.alarm_id;
      EXPECT_EQ(a.cause, Cause::kHostTiming);
      EXPECT_DOUBLE_EQ(a.value, 5.0);
      EXPECT_GE(a.wall_ns, kStart + ns(0.528 + 0.05));
      EXPECT_LE(a.wall_ns, kStart + ns(0.528 + 0.052));
    }
  }
  EXPECT_EQ(raised_id, cleared_id);
  const auto rep = m.report(kStart + ns(0.6));
  EXPECT_EQ(rep["deadline_misses"][kEstimateTopic]["total"], 5);
  EXPECT_EQ(rep["deadline_misses"][kEstimateTopic]["host_timing"], 5);
  EXPECT_EQ(rep["deadline_misses"][kEstimateTopic]["network"], 0);
  EXPECT_EQ(rep["deadline_misses"][kEstimateTopic]["dds_deadline_events"], 7);
  EXPECT_EQ(rep["deadline_misses"][kEstimateTopic]["by_writer"]["observer"]["total"], 5);
  ASSERT_EQ(rep["deadline_miss_episodes"].size(), 1u);
  EXPECT_NEAR(rep["deadline_miss_episodes"][0]["arrival_gap_ms"].get<double>(), 28.0, 1e-6);
  EXPECT_NEAR(rep["deadline_miss_episodes"][0]["publish_gap_ms"].get<double>(), 28.0, 1e-6);
}

TEST(MonitorDeadlines, AGapBelowTheDeadlineIsNoMiss) {
  SyntheticRun run;
  run.estimate_silent = [](double t) { return t > 0.5005 && t < 0.5035; };  // 4 ms gap
  Monitor m = run.make();
  run.feed(m, 0.0, 0.7);
  EXPECT_EQ(m.deadline_misses(kEstimateTopic), 0u);
  EXPECT_TRUE(m.alarms().empty());
}

TEST(MonitorDeadlines, ANewSilenceDuringTheRecoveryRaisesANewAlarmAtOnce) {
  SyntheticRun run;
  run.estimate_silent = [](double t) { return (t > 0.5005 && t < 0.5195) || (t > 0.5305 && t < 0.5495); };
  Monitor m = run.make();
  run.feed(m, 0.0, 0.7);
  ASSERT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 2u);
  EXPECT_EQ(count_alarms(m, AlarmKind::kCleared), 2u);
  std::vector<std::int64_t> raised;
  for (const auto& a : m.alarms())
    if (a.kind == AlarmKind::kDeadlineMiss) raised.push_back(a.wall_ns);
  // The second silence (last estimate received at 0.5304) is reported a deadline later.
  EXPECT_GE(raised[1], kStart + ns(0.5354));
  EXPECT_LE(raised[1], kStart + ns(0.5367));
}

TEST(MonitorDeadlines, LiveAndOfflineCountTheSameFromTheSameTimestamps) {
  // The same stream fed with a tick every 1 ms (live) or only at the samples (a recording)
  // counts the same misses: the decision is a function of the receive and publish times.
  SyntheticRun run;
  run.estimate_silent = [](double t) { return t > 0.3005 && t < 0.3235; };
  run.stall_from = 0.6;
  run.stall_to = 0.6137;
  Monitor live = run.make();
  run.feed(live, 0.0, 1.0);
  live.finish(kStart + ns(1.0));
  SyntheticRun recorded = run;
  recorded.offline = true;
  Monitor offline = recorded.make();
  recorded.feed(offline, 0.0, 1.0);
  offline.finish(kStart + ns(1.0));
  EXPECT_EQ(live.deadline_misses(kEstimateTopic), 4u + 2u);
  EXPECT_EQ(live.deadline_misses(kEstimateTopic, Cause::kHostTiming), 4u);
  EXPECT_EQ(live.deadline_misses(kEstimateTopic, Cause::kNetwork), 2u);
  EXPECT_EQ(live.deadline_misses(kStateTopic, Cause::kNetwork), 2u);
  for (const char* topic : {kStateTopic, kTruthTopic, kEstimateTopic, kReferenceTopic, kCommandTopic}) {
    for (Cause c : {Cause::kHostTiming, Cause::kNetwork, Cause::kNone})
      EXPECT_EQ(offline.deadline_misses(topic, c), live.deadline_misses(topic, c)) << topic << " " << to_string(c);
    EXPECT_EQ(offline.late_sender_misses(topic), live.late_sender_misses(topic)) << topic;
  }
  EXPECT_EQ(live.late_sender_misses(kEstimateTopic), 4u);  // the observer's silence, not the stall
  EXPECT_EQ(live.late_sender_misses(kStateTopic), 0u);
  EXPECT_EQ(count_alarms(offline, AlarmKind::kDeadlineMiss), count_alarms(live, AlarmKind::kDeadlineMiss));
}

TEST(MonitorDeadlines, TheNextDueTimeIsTheNextMissOfASilence) {
  SyntheticRun run;
  run.estimate_silent = [](double t) { return t > 0.5005 && t < 0.5275; };
  Monitor m = run.make();
  EXPECT_EQ(m.next_due_ns(), kStart + ns(run.cfg.start_timeout_s));  // nothing yet: the watchdog
  run.feed(m, 0.0, 0.503);
  // The last estimate arrived at 0.5004: its first miss falls due 5 ms later (+ 1 us margin).
  const std::int64_t due = kStart + ns(0.5054) + 1000;
  ASSERT_EQ(m.next_due_ns(), due);
  m.tick(due - 2000);
  EXPECT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 0u);
  m.tick(due);
  EXPECT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 1u);
  // Next: the state and truth (last received at 0.5035), the command (0.5037), each one miss
  // later, then the estimates' second miss.
  EXPECT_EQ(m.next_due_ns(), kStart + ns(0.5085) + 1000);
  for (int n = 0; n < 2; ++n) m.tick(m.next_due_ns());  // state and truth at once, then the command
  EXPECT_EQ(m.deadline_misses(kStateTopic), 1u);
  EXPECT_EQ(m.deadline_misses(kTruthTopic), 1u);
  EXPECT_EQ(m.deadline_misses(kCommandTopic), 1u);
  EXPECT_EQ(m.next_due_ns(), kStart + ns(0.5104) + 1000);
  m.finish(kStart + ns(0.51));
  EXPECT_EQ(m.next_due_ns(), std::numeric_limits<std::int64_t>::max());  // a finished run has no rule left
}

TEST(MonitorDeadlines, TickingOnlyWhenSomethingFallsDueDecidesAsTickingEveryMillisecond) {
  // Two silences, the second during the first's recovery, and the clearing of both: the
  // monitor process ticks at next_due_ns() only, and must count and alarm as a 1 ms tick does,
  // each alarm at the due instant rather than up to a tick later.
  SyntheticRun run;
  run.estimate_silent = [](double t) { return (t > 0.5005 && t < 0.5195) || (t > 0.5305 && t < 0.5495); };
  Monitor every_ms = run.make();
  run.feed(every_ms, 0.0, 0.8);
  SyntheticRun by_due = run;
  by_due.by_due = true;
  Monitor m = by_due.make();
  by_due.feed(m, 0.0, 0.8);
  for (const char* topic : {kStateTopic, kTruthTopic, kEstimateTopic, kCommandTopic}) {
    for (Cause c : {Cause::kHostTiming, Cause::kNetwork, Cause::kNone})
      EXPECT_EQ(m.deadline_misses(topic, c), every_ms.deadline_misses(topic, c)) << topic << " " << to_string(c);
  }
  ASSERT_EQ(count_alarms(every_ms, AlarmKind::kDeadlineMiss), 2u);
  ASSERT_EQ(count_alarms(every_ms, AlarmKind::kCleared), 2u);
  ASSERT_EQ(m.alarms().size(), every_ms.alarms().size());
  for (std::size_t i = 0; i < m.alarms().size(); ++i) {
    const Alarm& a = m.alarms()[i];
    const Alarm& b = every_ms.alarms()[i];
    EXPECT_EQ(a.kind, b.kind) << i;
    EXPECT_EQ(a.subject, b.subject) << i;
    EXPECT_EQ(a.cause, b.cause) << i;
    EXPECT_LE(a.wall_ns, b.wall_ns) << i;
    EXPECT_LT(b.wall_ns - a.wall_ns, ns(0.001)) << i;
  }
}

TEST(MonitorWatchdog, ARequiredTopicWithNoFirstSampleRaisesStartTimeoutAndItsFirstSampleClearsIt) {
  MonitorConfig cfg;
  cfg.start_timeout_s = 2.0;
  cfg.deadline_period_s = 100.0;  // the one state's silence is not what this test is about
  Monitor m(cfg, kStart);
  StateSample s;
  s.meta.publish_ns = kStart + ns(0.5);
  s.meta.source_id = "plant";
  s.eta.assign(kN, 0.0);
  m.on_state(s);
  m.tick(kStart + ns(1.99));
  EXPECT_TRUE(m.alarms().empty());
  m.tick(kStart + ns(2.0));
  ASSERT_EQ(m.alarms().size(), 3u);  // estimate, reference, command; not state
  for (const auto& a : m.alarms()) {
    EXPECT_EQ(a.kind, AlarmKind::kStartTimeout);
    EXPECT_EQ(a.cause, Cause::kNotStarted);
    EXPECT_NE(a.subject, kStateTopic);
  }
  m.tick(kStart + ns(3.0));
  EXPECT_EQ(m.alarms().size(), 3u);  // fires once
  CommandSample c;
  c.meta.publish_ns = kStart + ns(3.5);
  c.meta.source_id = "controller/x";
  m.on_command(c);
  ASSERT_EQ(m.alarms().size(), 4u);
  EXPECT_EQ(m.alarms().back().kind, AlarmKind::kCleared);
  const auto rep = m.report(kStart + ns(4.0));
  EXPECT_EQ(rep["start_watchdog"]["missing"],
            nlohmann::json::array({kEstimateTopic, kReferenceTopic, kCommandTopic}));
  EXPECT_EQ(rep["start_watchdog"]["started_late"], nlohmann::json::array({kCommandTopic}));
  EXPECT_EQ(m.take_new_alarms().size(), 4u);
  EXPECT_TRUE(m.take_new_alarms().empty());
}

TEST(MonitorReport, HasEveryFieldOfTheSchema) {
  SyntheticRun run;
  run.cfg.start_timeout_s = 1.0;
  Monitor m = run.make();
  run.feed(m, 0.0, 2.2);
  PlantLoopReport r;
  r.meta.publish_ns = kStart + ns(2.2);
  r.p50 = 0.0005;
  r.p99 = 0.001;
  r.max = 0.004;
  m.on_plant_loop(r);
  m.finish(kStart + ns(2.3));
  const auto j = m.report(kStart + ns(2.3));
  for (const char* key : {"schema", "duration_s", "config", "verdicts", "latency_budget_ms", "all_held",
                          "deadline_misses", "deadline_miss_causes", "deadline_miss_episodes", "latency", "promises",
                          "alarms", "alarm_counts", "start_watchdog"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_NEAR(j["duration_s"].get<double>(), 2.3, 1e-9);
  for (const char* link : {"state", "estimate", "command", "state_to_command", "state_to_estimate",
                           "plant_loop"}) {
    ASSERT_TRUE(j["latency"].contains(link)) << link;
    for (const char* k : {"count", "p50_ms", "p99_ms", "max_ms"}) EXPECT_TRUE(j["latency"][link].contains(k));
  }
  EXPECT_EQ(j["latency"]["state"]["count"], 2201);
  EXPECT_NEAR(j["latency"]["state"]["p50_ms"].get<double>(), 0.5, 0.02);
  EXPECT_NEAR(j["latency"]["state_to_command"]["p50_ms"].get<double>(), 0.4, 0.01);
  EXPECT_NEAR(j["latency"]["state_to_estimate"]["p50_ms"].get<double>(), 0.2, 0.01);
  EXPECT_EQ(j["latency"]["plant_loop"]["count"], 1);
  EXPECT_DOUBLE_EQ(j["latency"]["plant_loop"]["max_ms"].get<double>(), 4.0);
  ASSERT_EQ(j["promises"].size(), 2u);
  for (const auto& p : j["promises"]) {
    for (const char* k : {"subject", "kind", "quantity", "t0_s", "deadline_s", "verdict", "level", "cause",
                          "paper_band", "operational", "detail"})
      EXPECT_TRUE(p.contains(k)) << k;
    for (const char* k : {"band", "verdict", "worst_after_deadline", "margin", "raw_p50_after_deadline",
                          "raw_p99_after_deadline", "first_violation_t_s"})
      EXPECT_TRUE(p["paper_band"].contains(k)) << k;
    for (const char* k : {"tolerance", "persistence_s", "worst_after_deadline", "lost_at_t_s"})
      EXPECT_TRUE(p["operational"].contains(k)) << k;
    EXPECT_EQ(p["verdict"], "held");
    EXPECT_EQ(p["level"], "held");
    EXPECT_EQ(p["cause"], "none");
    // No quantile above the maximum it summarises.
    EXPECT_LE(p["paper_band"]["raw_p50_after_deadline"].get<double>(),
              p["paper_band"]["worst_after_deadline"].get<double>());
  }
  EXPECT_EQ(j["all_held"], true);
  EXPECT_EQ(j["start_watchdog"]["timeout_s"], run.cfg.start_timeout_s);
  EXPECT_EQ(j["start_watchdog"]["fired"], false);  // nothing was missing
  EXPECT_EQ(j["start_watchdog"]["checked"], true);
}

TEST(MonitorReport, TheConfigRoundTripsThroughTheReport) {
  MonitorConfig c;
  c.tracking_operational_tolerance = 0.2;
  c.deadline_period_s = 0.004;
  c.required_topics = {kStateTopic};
  Monitor m(c, kStart);
  m.finish(kStart);
  const MonitorConfig back = MonitorConfig::from_json(m.report(kStart)["config"], "report");
  EXPECT_EQ(back.to_json(), c.to_json());
  nlohmann::json bad = c.to_json();
  bad["window_s"] = -1.0;
  try {
    (void)MonitorConfig::from_json(bad, "r.json: config");
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("monitor.window_s"), std::string::npos) << e.what();
  }
  bad = c.to_json();
  bad["tolerance"] = 1.0;
  EXPECT_THROW((void)MonitorConfig::from_json(bad, "r.json: config"), config::ConfigError);
}

class MonitorConfigFile : public ::testing::Test {
 protected:
  // One file per process: ctest runs each test of this fixture as its own process, in parallel.
  std::string path_ = ::testing::TempDir() + "/monitor_config_test_" + std::to_string(::getpid()) + ".yaml";
  void write(const std::string& text) { std::ofstream(path_) << text; }
  void TearDown() override { std::remove(path_.c_str()); }
};

TEST_F(MonitorConfigFile, TheDeployedFileLoads) {
  const MonitorConfig c = MonitorConfig::load(std::string(SKYARM_SOURCE_DIR) + "/deploy/config/monitor.yaml");
  // The built-in defaults are the deployed file's values (recheck without a config).
  EXPECT_EQ(c.to_json(), MonitorConfig().to_json());
  EXPECT_DOUBLE_EQ(c.observer_band, 0.01);
  EXPECT_DOUBLE_EQ(c.tracking_band, 0.01);
  EXPECT_EQ(c.required_topics.size(), 4u);
}

TEST_F(MonitorConfigFile, ValuesAndShortTopicNamesAreRead) {
  write("monitor:\n  tracking_operational_tolerance: 0.2\n  required_topics: [state, skyarm/controller/command]\n"
        "node:\n  source_id: m\n");
  const MonitorConfig c = MonitorConfig::load(path_);
  EXPECT_DOUBLE_EQ(c.tracking_operational_tolerance, 0.2);
  EXPECT_EQ(c.required_topics, (std::vector<std::string>{kStateTopic, kCommandTopic}));
}

// The booleans of every configuration file (config::parse_boolean).
TEST_F(MonitorConfigFile, CheckDeadlinesTakesTheOneBooleanRule) {
  for (const auto& [text, want] : std::vector<std::pair<std::string, bool>>{
           {"true", true}, {"True", true}, {"TRUE", true}, {"false", false}, {"False", false}, {"FALSE", false}}) {
    write("monitor:\n  check_deadlines: " + text + "\n");
    EXPECT_EQ(MonitorConfig::load(path_).check_deadlines, want) << text;
  }
  for (const std::string bad : {"yes", "no", "on", "off", "y", "n", "1", "0", "\"false\""}) {
    write("monitor:\n  check_deadlines: " + bad + "\n");
    try {
      MonitorConfig::load(path_);
      ADD_FAILURE() << "accepted check_deadlines: " << bad;
    } catch (const config::ConfigError& e) {
      EXPECT_EQ(e.key(), "monitor.check_deadlines") << bad;
      EXPECT_NE(e.problem().find("expected true or false"), std::string::npos) << e.problem();
    }
  }
}

TEST_F(MonitorConfigFile, BadInputIsAConfigErrorNamingTheKey) {
  auto error_of = [&](const std::string& text) -> std::string {
    write(text);
    try {
      MonitorConfig::load(path_);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of("monitor:\n  tracking_tolerence: 0.1\n").find("monitor.tracking_tolerence: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of("monitor:\n  observer_band: -1\n").find("monitor.observer_band"), std::string::npos);
  // The old single-level key is gone: named, not silently ignored.
  EXPECT_NE(error_of("monitor:\n  observer_tolerance: 0.05\n").find("monitor.observer_tolerance: unknown key"),
            std::string::npos);
  EXPECT_NE(error_of("monitor:\n  window_s: abc\n").find("monitor.window_s"), std::string::npos);
  EXPECT_NE(error_of("monitor:\n  required_topics: [state, status]\n").find("monitor.required_topics[1]"),
            std::string::npos);
  EXPECT_NE(error_of("monitor:\n  latency_quantile: 1.5\n").find("monitor.latency_quantile"), std::string::npos);
  EXPECT_NE(error_of("monitor: [1, 2]\n").find("expected a mapping"), std::string::npos);
  MonitorConfig bad;
  bad.window_s = 0.0;
  EXPECT_THROW(Monitor(bad, kStart), std::invalid_argument);
}

}  // namespace
}  // namespace skyarm::monitor
