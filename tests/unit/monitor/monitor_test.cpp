// common/monitor (the guarantee monitor's DDS-free core): every rule on synthetic streams.
// A small 1 kHz "run" generator feeds states on a known trajectory, truth, estimates,
// references and commands with chosen errors, latencies, gaps and flags; each test changes one
// thing and checks the verdict, the cause, the alarm and the report.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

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
std::vector<double> ref_vel(double t) { return {-20 * std::sin(t), 20 * std::cos(t), 0, 0, 0, 0, 0, 0}; }
std::vector<double> ref_acc(double t) { return {-20 * std::cos(t), -20 * std::sin(t), 0, 0, 0, 0, 0, 0}; }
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
  double reference_lag = 0.0005;  // s of sim time the reference is behind the state
  std::uint64_t seq0 = 0;         // first state seq (a second epoch restarts at 0)

  void feed(Monitor& m, double from, double to) const {
    ObserverContract oc;
    oc.meta.epoch = epoch;
    oc.meta.state_seq = seq0;
    oc.meta.sim_time = from;
    oc.meta.publish_ns = kStart + ns(from);
    oc.tc1 = tc1;
    oc.t0 = observer_t0;
    oc.sigma = sigma;
    m.on_observer_contract(oc);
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
      m.on_controller_contract(cc);

      const double tr = t - reference_lag;
      ReferenceSample r;
      r.meta = meta("reference", kNoInput, 0.0003);
      r.meta.sim_time = tr;
      r.eta_d = ref_pos(tr);
      r.eta_dot_d = ref_vel(tr);
      r.eta_ddot_d = ref_acc(tr);
      m.on_reference(r);

      if (truth) {
        TruthSample ts;
        ts.meta = meta("plant", k, state_latency(t));
        ts.delta = delta_of(t, disturbance_rate);
        m.on_truth(ts);
      }
      StateSample s;
      s.meta = meta("plant", k, state_latency(t));
      s.eta = ref_pos(t);
      s.eta[0] += tracking_error(t);
      s.saturated = saturated(t);
      m.on_state(s);

      if (!estimate_silent(t)) {
        EstimateSample e;
        e.meta = meta("observer", k, 0.0004);
        e.meta.publish_ns = pub + ns(0.0002);
        e.delta_hat = delta_of(t, disturbance_rate);
        e.delta_hat[1] += observer_error(t);
        e.s.assign(kN, 0.0);
        e.s[1] = -observer_error(t);
        m.on_estimate(e);
      }
      CommandSample c;
      c.meta = meta(controller.c_str(), k, 0.0003);
      c.meta.publish_ns = pub + ns(0.0004);
      c.controller_id = controller;
      m.on_command(c);
      m.tick(pub + ns(0.0006));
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
  EXPECT_NEAR(*obs->margin(), run.cfg.observer_tolerance - 1e-3, 1e-9);
  EXPECT_EQ(pt->verdict, Verdict::kHeld);
  EXPECT_EQ(pt->subject, "controller/pt-aftsmc");
  EXPECT_DOUBLE_EQ(pt->deadline, 2.0);
  // The reference is 0.5 ms behind the state on a 20 m/s trajectory (1 cm off if used as is):
  // carried to the state's time by its derivatives, only the injected 1e-3 remains.
  EXPECT_NEAR(*pt->worst_after_deadline, 1e-3, 1e-6);
  EXPECT_TRUE(m.all_held());
  EXPECT_EQ(count_alarms(m, AlarmKind::kPromiseBroken), 0u);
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
  EXPECT_NEAR(ps[0].raw_max_after_deadline, 0.5, 1e-12);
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
  SyntheticRun run;
  run.state_latency = [](double t) { return t > 1.6 ? 0.030 : 0.0005; };
  run.tracking_error = [](double t) { return t > 1.7 ? 0.5 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 2.5);
  const Promise* pt = find(m.finish(kStart + ns(2.6)), "pt-aftsmc");
  ASSERT_TRUE(pt);
  EXPECT_EQ(pt->verdict, Verdict::kBroken);
  EXPECT_EQ(pt->cause, Cause::kLatency);
  EXPECT_NE(pt->detail.find("state latency"), std::string::npos) << pt->detail;
  ASSERT_EQ(count_alarms(m, AlarmKind::kPromiseBroken), 1u);  // one alarm per arming
  for (const auto& a : m.alarms()) {
    if (a.kind != AlarmKind::kPromiseBroken) continue;
    EXPECT_EQ(a.cause, Cause::kLatency);
    EXPECT_EQ(a.subject, "controller/pt-aftsmc");
    EXPECT_DOUBLE_EQ(a.bound, run.cfg.tracking_tolerance);
    EXPECT_NEAR(a.t_check, 2.0, 1e-9);  // the first check after the deadline was already out
  }
  EXPECT_FALSE(m.all_held());
}

TEST(MonitorCauses, DeadlineMissesInTheWindowAreLatency) {
  SyntheticRun run;
  run.observer_error = [](double t) { return t > 1.2 ? 0.2 : 1e-3; };
  Monitor m = run.make();
  run.feed(m, 0.0, 1.1);
  m.record_deadline_missed(kEstimateTopic, 3, kStart + ns(1.05));
  run.feed(m, 1.101, 1.5);  // (the contract repeats unchanged: no re-arm)
  const Promise* obs = find(m.finish(kStart + ns(1.6)), "observer");
  ASSERT_TRUE(obs);
  EXPECT_EQ(obs->verdict, Verdict::kBroken);
  EXPECT_EQ(obs->cause, Cause::kLatency);
  EXPECT_NE(obs->detail.find("deadline miss"), std::string::npos) << obs->detail;
  ASSERT_EQ(m.promises().size(), 2u);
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
  EXPECT_EQ(count_alarms(m, AlarmKind::kPromiseBroken), 2u);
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
  EXPECT_EQ(pt->verdict, Verdict::kHeld);
  EXPECT_NEAR(pt->raw_max_after_deadline, 0.3, 1e-6);
  EXPECT_LT(*pt->worst_after_deadline, 2e-3);

  run.tracking_error = [](double t) { return (t > 2.1 && t < 2.15) ? 0.3 : 1e-3; };  // 50 ms
  Monitor m2 = run.make();
  run.feed(m2, 0.0, 2.5);
  EXPECT_EQ(find(m2.finish(kStart + ns(2.6)), "pt-aftsmc")->verdict, Verdict::kBroken);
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
  run.estimate_silent = [](double t) { return t > 0.5 && t < 0.53; };
  Monitor m = run.make();
  run.feed(m, 0.0, 0.5);
  // DDS reports the silence: 2 misses, then 3 more. Attributed to the last writer seen.
  m.record_deadline_missed(kEstimateTopic, 2, kStart + ns(0.510));
  ASSERT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 1u);
  m.record_deadline_missed(kEstimateTopic, 3, kStart + ns(0.525));
  EXPECT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 1u);  // same episode
  EXPECT_EQ(count_alarms(m, AlarmKind::kCleared), 0u);
  run.feed(m, 0.501, 0.6);  // estimates return at 0.53; 50 ms later the alarm clears
  EXPECT_EQ(m.deadline_misses(kEstimateTopic), 5u);
  EXPECT_EQ(m.deadline_misses(kEstimateTopic, "observer"), 5u);
  EXPECT_EQ(m.deadline_misses(kStateTopic), 0u);
  std::uint64_t raised_id = 99, cleared_id = 98;
  for (const auto& a : m.alarms()) {
    if (a.kind == AlarmKind::kDeadlineMiss) {
      raised_id = a.alarm_id;
      EXPECT_EQ(a.subject, kEstimateTopic);
      EXPECT_EQ(a.writer, "observer");
      EXPECT_EQ(a.cause, Cause::kLatency);
      EXPECT_EQ(a.wall_ns, kStart + ns(0.510));
    }
    if (a.kind == AlarmKind::kCleared) {
      cleared_id = a.alarm_id;
      EXPECT_DOUBLE_EQ(a.value, 5.0);
      EXPECT_GE(a.wall_ns, kStart + ns(0.530 + 0.05));  // estimates resumed at 0.530
      EXPECT_LE(a.wall_ns, kStart + ns(0.530 + 0.052));
    }
  }
  EXPECT_EQ(raised_id, cleared_id);
  const auto rep = m.report(kStart + ns(0.6));
  EXPECT_EQ(rep["deadline_misses"][kEstimateTopic]["total"], 5);
  EXPECT_EQ(rep["deadline_misses"][kEstimateTopic]["by_writer"]["observer"], 5);
}

TEST(MonitorDeadlines, ANewSilenceDuringTheRecoveryRaisesANewAlarmAtOnce) {
  SyntheticRun run;
  run.estimate_silent = [](double t) { return (t > 0.5 && t < 0.52) || (t > 0.53 && t < 0.55); };
  Monitor m = run.make();
  run.feed(m, 0.0, 0.51);
  m.record_deadline_missed(kEstimateTopic, 1, kStart + ns(0.5055));
  run.feed(m, 0.511, 0.535);  // resumes at 0.520, silent again from 0.531
  m.record_deadline_missed(kEstimateTopic, 1, kStart + ns(0.5360));
  run.feed(m, 0.536, 0.7);
  ASSERT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 2u);
  EXPECT_EQ(count_alarms(m, AlarmKind::kCleared), 2u);
  std::vector<std::int64_t> raised;
  for (const auto& a : m.alarms())
    if (a.kind == AlarmKind::kDeadlineMiss) raised.push_back(a.wall_ns);
  EXPECT_EQ(raised[1], kStart + ns(0.5360));  // the second silence, reported when DDS said so
  // A miss that DDS reports late (timestamped before the resumption) stays in its episode.
  SyntheticRun r2;
  r2.estimate_silent = [](double t) { return t > 0.5 && t < 0.52; };
  Monitor m2 = r2.make();
  r2.feed(m2, 0.0, 0.525);
  m2.record_deadline_missed(kEstimateTopic, 3, kStart + ns(0.5150));
  r2.feed(m2, 0.526, 0.7);
  EXPECT_EQ(count_alarms(m2, AlarmKind::kDeadlineMiss), 1u);
  EXPECT_EQ(count_alarms(m2, AlarmKind::kCleared), 1u);
}

TEST(MonitorDeadlines, OfflineMissesAreInferredFromArrivalGaps) {
  SyntheticRun run;
  run.cfg.infer_deadline_misses = true;
  run.estimate_silent = [](double t) { return t > 0.5 && t < 0.5225; };  // 23 ms gap
  Monitor m = run.make();
  m.record_deadline_missed(kEstimateTopic, 7, kStart);  // ignored offline
  run.feed(m, 0.0, 0.7);
  // Arrivals at 0.5004 and 0.5234 (+0.4 ms): a 23 ms gap = 4 deadline periods of 5 ms.
  EXPECT_EQ(m.deadline_misses(kEstimateTopic), 4u);
  EXPECT_EQ(m.deadline_misses(kEstimateTopic, "observer"), 4u);
  EXPECT_EQ(count_alarms(m, AlarmKind::kDeadlineMiss), 1u);
  EXPECT_EQ(count_alarms(m, AlarmKind::kCleared), 1u);
  EXPECT_EQ(m.deadline_misses(kStateTopic), 0u);
}

TEST(MonitorWatchdog, ARequiredTopicWithNoFirstSampleRaisesStartTimeoutAndItsFirstSampleClearsIt) {
  MonitorConfig cfg;
  cfg.start_timeout_s = 2.0;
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
  for (const char* key : {"duration_s", "latency_budget_s", "all_held", "deadline_misses", "latency", "promises",
                          "alarms", "start_watchdog"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_NEAR(j["duration_s"].get<double>(), 2.3, 1e-9);
  for (const char* link : {"state", "estimate", "command", "reference", "state_to_command", "state_to_estimate",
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
    for (const char* k : {"subject", "kind", "t0", "deadline", "tolerance", "worst_after_deadline", "margin",
                          "verdict", "cause", "detail"})
      EXPECT_TRUE(p.contains(k)) << k;
    EXPECT_EQ(p["verdict"], "held");
    EXPECT_EQ(p["cause"], "none");
  }
  EXPECT_EQ(j["all_held"], true);
  EXPECT_EQ(j["start_watchdog"]["timeout_s"], run.cfg.start_timeout_s);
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
  EXPECT_GT(c.observer_tolerance, 0.0);
  EXPECT_GT(c.tracking_tolerance, 0.0);
  EXPECT_EQ(c.required_topics.size(), 4u);
  EXPECT_FALSE(c.infer_deadline_misses);
}

TEST_F(MonitorConfigFile, ValuesAndShortTopicNamesAreRead) {
  write("monitor:\n  tracking_tolerance: 0.2\n  required_topics: [state, skyarm/controller/command]\n"
        "node:\n  source_id: m\n");
  const MonitorConfig c = MonitorConfig::load(path_);
  EXPECT_DOUBLE_EQ(c.tracking_tolerance, 0.2);
  EXPECT_EQ(c.required_topics, (std::vector<std::string>{kStateTopic, kCommandTopic}));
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
  EXPECT_NE(error_of("monitor:\n  observer_tolerance: -1\n").find("monitor.observer_tolerance"), std::string::npos);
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
