#pragma once
/// @file
/// The guarantee monitor's core: plain structs in, verdicts, alarms and a JSON report out. No
/// DDS, no logging, no clock of its own: every input carries its times, so the same code checks
/// a live run (components/monitor feeds it from DDS) and a recording (`skyarm recheck` feeds it
/// the samples of an MCAP file with the recorder's arrival times). docs/monitor.md explains the
/// rules and the report; docs/metrics.md defines the quantities.
///
/// Two levels per promise
///   1. The paper's band (primary verdict, `verdict`): every check after the deadline must be
///      within `band`, raw, sample by sample, exactly as the recorder's summary.json checks it
///      (common/sim/metrics.cpp), against observer_band / tracking_band: the scenario's
///      metrics bands (the monitor process and `skyarm recheck` take them from the scenario
///      when they have it). The first check over the band breaks the promise and raises
///      ALARM_PROMISE_BROKEN with its cause, as soon as that is decided (below).
///   2. The operational tolerance (`level`): a persistent value (the smallest over the last
///      *_persistence_s of sim time) over *_operational_tolerance means the promise is "lost";
///      broken against the band but within the tolerance is "degraded"; "held" otherwise.
///
///   observer (Theorem 1): ||delta - delta_hat|| after t0 + Tc1; delta from the truth topic
///     matched BY SEQUENCE (estimate.state_seq == truth.seq). With no truth in the epoch (a real
///     aircraft), ||S|| is checked instead (source "S").
///   PT-AFTSMC (Theorem 3): max_i |eta_i - eta_d,i(t)| after t0 + Tc2 + Tc3 of the ACTIVE
///     controller; eta_d(t) evaluated at the state's sim time t from the reference segment in
///     force at t (sim::ReferenceTrack: exact, the closed form the controllers evaluate too).
///
/// Verdicts: held, broken (latched; also when the run went past the deadline with nothing
/// checkable after it), pending (deadline not reached, or re-armed before it), not_checked (a
/// law that promises nothing). Non-finite errors are checked as kNonFinite.
///
/// Re-arm: a new epoch, a new contract t0 or a new active controller closes the record
/// (superseded) and opens a new one; a record re-armed within window_s of arming and not broken
/// is dropped (start-up churn).
///
/// Cause of a broken promise, first match, over the window_s (+ persistence) of the senders'
/// publish times before the broken check. Only what the samples carry decides it (their
/// header times and the plant's applied-command fields), never when this receiver got them, so
/// the live monitor and `skyarm recheck` of the recording (another receiver) name the same
/// cause:
///   CAUSE_LATENCY           a loop link's window latency quantile exceeds latency_budget_s:
///                           state_to_estimate, state_to_command (publish to publish), or loop
///                           (the plant's applied_command_age: state published -> its command
///                           applied, less one control period, the most it can have waited for
///                           the step)
///   CAUSE_HOST_TIMING       >= window_misses deadline misses in a sender's own publish times
///                           (consecutive samples of one writer more than deadline_period_s
///                           apart: it was late, or waited for a late input)
///   CAUSE_NETWORK           the plant applied a command older than deadline_period_s (or none)
///                           >= window_misses times while every sender was on time
///   CAUSE_DISTURBANCE_RATE  max ||d delta/dt|| from truth > the observer's sigma
///   CAUSE_SATURATION        a saturated state
///   CAUSE_OTHER             none of these
/// The cause is decided, and the alarm raised, once every loop topic still flowing has
/// delivered a sample published after the broken check (a writer's samples arrive in order, so
/// nothing published before it is still to come), or after kCauseSettle_s of later samples.
/// When the plant had applied no command for over a deadline at the check (its safe action),
/// the cause is that of the window ending at its last applied command, decided when the loop
/// stopped.
///
/// Deadline misses, decided on the monitor's clock from timestamps a recording holds too: a
/// miss is deadline_period_s of silence on a periodic topic measured between arrivals (the
/// receive time of the last sample to the next one, or to now while silent); a gap of g counts
/// floor(g / period) misses, as DDS counts them, attributed to the writer that fell silent. The
/// gap's cause is host when the sender's publish times (header.publish_time_ns) of the two
/// samples are also more than a period apart, network otherwise. DDS's own deadline callback is
/// only counted for comparison (dds_deadline_events), never alarmed on. Episode: the first miss
/// of a silence raises ALARM_DEADLINE_MISS (its cause is known when the writer's next sample
/// arrives; the report and the CLEARED alarm carry it), ALARM_CLEARED follows clear_after_s of
/// flow without a miss.
///
/// Configuration consistency (docs/architecture.md, "Configuration consistency"): every
/// process's effective configuration (skyarm/config/effective) is compared with the plant's,
/// the plant being the writer of the state topic (until a state arrives, with the source named
/// "plant"). A process whose configuration differs raises ALARM_CONFIG_MISMATCH once per
/// configuration (subject and writer: that process), naming the differing keys; the report's
/// "configuration" section lists every process and `configuration_consistent()` says whether
/// all agree. Promise verdicts do not depend on it.
///
/// Start watchdog: start_timeout_s after `start_wall_ns`, each required topic without a first
/// sample raises ALARM_START_TIMEOUT (CAUSE_NOT_STARTED); its first sample clears it.
///
/// Times: `*_ns` are wall-clock ns (CLOCK_REALTIME, as SampleHeader.publish_time_ns); sim_time
/// in s. Samples are fed in arrival order. Thread-safety: none; one owner.

#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/config/effective_config.h"
#include "common/monitor/window_series.h"
#include "common/sim/reference_track.h"
#include "common/stats/latency_histogram.h"

namespace skyarm::monitor {

/// Topic names (the same strings as common/runtime/topics.h; components/monitor checks it).
inline constexpr const char* kStateTopic = "skyarm/plant/state";
inline constexpr const char* kTruthTopic = "skyarm/plant/truth";
inline constexpr const char* kEstimateTopic = "skyarm/observer/estimate";
inline constexpr const char* kReferenceTopic = "skyarm/reference/trajectory";
inline constexpr const char* kCommandTopic = "skyarm/controller/command";

/// The check value of a non-finite error (a diverged plant): the largest finite double, so the
/// JSON report stays valid.
inline constexpr double kNonFinite = std::numeric_limits<double>::max();

/// SampleHeader's "no input" sentinel.
inline constexpr std::uint64_t kNoInput = std::numeric_limits<std::uint64_t>::max();

enum class Verdict { kHeld, kBroken, kPending, kNotChecked };
enum class Cause { kNone, kLatency, kDisturbanceRate, kSaturation, kNotStarted, kOther, kHostTiming, kNetwork };
/// The operational second level of a promise (see the file comment).
enum class Level { kNone, kHeld, kDegraded, kLost };
/// Same order as idl AlarmKind / AlarmCause (components/monitor converts by value).
enum class AlarmKind { kDeadlineMiss, kStartTimeout, kPromiseBroken, kCleared, kConfigMismatch };

const char* to_string(Verdict v);   ///< "held" | "broken" | "pending" | "not_checked"
const char* to_string(Cause c);     ///< "none" | "latency" | "disturbance_rate" | "saturation" | "not_started" | "other" | "host_timing" | "network"
const char* to_string(Level l);     ///< "none" | "held" | "degraded" | "lost"
const char* to_string(AlarmKind k); ///< "deadline_miss" | "start_timeout" | "promise_broken" | "cleared" | "config_mismatch"

/// The header fields the monitor uses, plus when the monitor received the sample.
struct Meta {
  std::uint64_t seq = 0;
  std::uint32_t epoch = 0;
  double sim_time = 0.0;
  std::int64_t publish_ns = 0;  ///< header.publish_time_ns (wall)
  std::int64_t receive_ns = 0;  ///< wall clock at arrival; 0 = unknown (then publish_ns is used)
  std::string source_id;
  std::uint64_t state_seq = kNoInput;
};

struct StateSample {
  Meta meta;
  std::vector<double> eta;
  bool saturated = false;
  std::uint64_t applied_command_seq = kNoInput;  ///< PlantState.applied_command_seq
  double applied_command_age = -1.0;            ///< s, PlantState.applied_command_age (< 0 unknown)
};
struct TruthSample {
  Meta meta;
  std::vector<double> delta;
};
struct EstimateSample {
  Meta meta;
  std::vector<double> delta_hat;
  std::vector<double> s;
};
struct ReferenceSample {  ///< ReferenceSegment: eta_d(t) from segment.t_start on
  Meta meta;
  sim::ReferenceSegment segment;
};
struct CommandSample {
  Meta meta;
  std::string controller_id;
};
struct ObserverContract {  ///< ObserverStatus
  Meta meta;
  double tc1 = 0.0, t0 = 0.0, sigma = 0.0;
};
struct ControllerContract {  ///< ControllerStatus
  Meta meta;
  std::string controller_id;
  std::string law;  ///< "ftsmc" | "aftsmc" | "pt-aftsmc"
  bool active = false;
  double tc2 = 0.0, tc3 = 0.0, t0 = 0.0;
};
struct ConfigSample {  ///< EffectiveConfig: a process's configuration
  Meta meta;                  ///< meta.source_id: the process
  std::uint64_t fingerprint = 0;
  /// Its entries; nullopt when the process sent its fingerprint only (too long for the message).
  std::optional<config::EffectiveConfig> entries;
};
struct PlantLoopReport {  ///< PlantStatus: the plant's own loop latency (s)
  Meta meta;
  double p50 = 0.0, p99 = 0.0, max = 0.0;
};

struct MonitorConfig {
  /// The paper's bands (the scenario's metrics.observer_band / tracking_band).
  double observer_band = 0.01;   ///< on ||delta - delta_hat|| (or ||S||)
  double tracking_band = 0.01;   ///< on max_i |eta_i - eta_d,i| (m or rad)
  /// The operational second level: a persistent value over these is "lost".
  double observer_operational_tolerance = 0.05;
  double tracking_operational_tolerance = 0.1;
  double observer_persistence_s = 0.02;
  double tracking_persistence_s = 0.02;
  double latency_budget_s = 0.002;    ///< the sweep's output
  double latency_quantile = 0.9;      ///< window quantile compared with the budget
  double window_s = 0.5;              ///< cause attribution window before a broken check
  int window_misses = 1;              ///< deadline misses in the window that make a cause
  double start_timeout_s = 10.0;
  std::vector<std::string> required_topics{kStateTopic, kEstimateTopic, kReferenceTopic, kCommandTopic};
  double deadline_period_s = 0.005;   ///< the DEADLINE QoS period: a miss is this much silence
  double clear_after_s = 0.05;        ///< samples flowing this long with no miss clear an alarm
  /// false: no deadline accounting (lockstep: a step has no wall-clock period). The monitor
  /// process sets it from --mode, recheck from the recording's mode.
  bool check_deadlines = true;
  double max_rate_dt_s = 0.02;        ///< truth pairs farther apart give no rate sample
  /// Strict YAML (deploy/config/monitor.yaml, section `monitor`): unknown keys, wrong types,
  /// out-of-range values throw config::ConfigError(file, key, problem).
  static MonitorConfig load(const std::string& path);
  /// The same keys as the YAML section (the report's "config": what the live monitor used).
  nlohmann::json to_json() const;
  /// From to_json()'s object (a report's "config"); throws config::ConfigError(where, key, problem).
  static MonitorConfig from_json(const nlohmann::json& j, const std::string& where);
  /// Throws std::invalid_argument naming the field if a value is out of range.
  void validate() const;
};

struct Alarm {
  std::uint64_t alarm_id = 0;
  AlarmKind kind = AlarmKind::kDeadlineMiss;
  Cause cause = Cause::kNone;
  std::string subject;  ///< promise subject ("observer", a controller_id) or topic
  std::string writer;   ///< source_id involved ("" if none)
  double value = 0.0;
  double bound = 0.0;
  double t_check = 0.0;  ///< sim time the check applies to (latest sim time for topic alarms)
  std::int64_t wall_ns = 0;  ///< when the monitor raised it (the triggering event's time)
  std::string detail;
};

struct Promise {
  std::string subject;   ///< "observer" or the controller_id
  std::string kind;      ///< "observer" | "pt-aftsmc" | the law that promises nothing
  std::uint32_t epoch = 0;
  double t0 = 0.0;
  double deadline = 0.0;  ///< sim time: t0 + Tc1, t0 + Tc2 + Tc3
  // Level 1: the paper's band, raw.
  double band = 0.0;
  std::optional<double> worst_after_deadline;  ///< largest raw value after the deadline
  std::optional<double> first_violation_t;     ///< sim time of the first raw value over the band
  stats::LatencyHistogram raw_after_deadline;  ///< distribution of the raw values (p50/p99)
  std::uint64_t checks_after_deadline = 0;
  std::uint64_t violations_after_deadline = 0; ///< raw values over the band
  // Level 2: the operational tolerance, persistent values.
  double tolerance = 0.0;
  double persistence_s = 0.0;
  std::optional<double> operational_worst_after_deadline;  ///< largest persistent value
  std::optional<double> lost_at_t;  ///< sim time the persistent value first exceeded the tolerance
  Level level = Level::kNone;
  double last_check_time = -1.0;  ///< sim time of the last check (before or after deadline)
  double armed_at = 0.0;          ///< sim time of the contract sample that armed it
  Verdict verdict = Verdict::kPending;
  Cause cause = Cause::kNone;
  bool applicable = true;   ///< false: a law with no predefined-time promise
  bool superseded = false;  ///< closed by a re-arm
  std::string source;       ///< observer: "truth" or "S"
  std::string detail;
  /// band - worst raw value after the deadline (negative: broken).
  std::optional<double> margin() const {
    if (!worst_after_deadline) return std::nullopt;
    return band - *worst_after_deadline;
  }
};

/// One deadline-miss episode (a silence of a writer on a topic), for the report.
struct MissEpisode {
  std::string topic, writer;
  std::uint64_t misses = 0;
  double arrival_gap_s = 0.0;   ///< receive time of the last sample to the next (or to the end)
  double publish_gap_s = -1.0;  ///< the sender's publish times of the same two samples (-1: none)
  Cause cause = Cause::kNone;   ///< kHostTiming, kNetwork, or kNone (never resumed)
  std::int64_t start_ns = 0;    ///< receive time of the last sample before the silence
};

class Monitor {
 public:
  /// `start_wall_ns`: when monitoring started (start watchdog, duration). Throws
  /// std::invalid_argument if the config is invalid.
  Monitor(const MonitorConfig& config, std::int64_t start_wall_ns);

  void on_state(const StateSample& s);
  void on_truth(const TruthSample& s);
  void on_estimate(const EstimateSample& s);
  void on_reference(const ReferenceSample& s);
  void on_command(const CommandSample& s);
  void on_observer_contract(const ObserverContract& c);
  void on_controller_contract(const ControllerContract& c);
  void on_plant_loop(const PlantLoopReport& r);
  void on_config(const ConfigSample& c);
  /// Every process's configuration heard so far equals the plant's (true while none is known).
  bool configuration_consistent() const;
  /// DDS's requested-deadline-missed status on `topic`: `count` new events. Counted in the
  /// report (dds_deadline_events) for comparison only: misses are decided on arrival gaps.
  void record_deadline_missed(const std::string& topic, std::uint64_t count);
  /// Time-driven rules (start watchdog, alarm clearing, gap inference): call regularly (the
  /// node: every loop pass; offline: with each sample's time), and once at the end.
  void tick(std::int64_t wall_ns);
  /// The earliest wall time (ns) at which tick() could raise or clear something if no sample
  /// arrives before then: the next deadline miss of an ongoing silence on a periodic topic,
  /// the end of a recovering alarm's clear_after_s, the start watchdog. INT64_MAX when none is
  /// pending. The node sleeps until then (or until the next batch of samples is due): a
  /// healthy 1 kHz loop with a 5 ms deadline wakes it ~250 times a second, not 1000.
  std::int64_t next_due_ns() const;

  /// Alarms raised since the last call, in order (the node publishes and logs them).
  std::vector<Alarm> take_new_alarms();
  const std::vector<Alarm>& alarms() const { return alarms_; }

  /// Closes open promises at `wall_ns` (held / pending / not_checked) and returns every
  /// promise record (closed by re-arm and current, in arming order). Idempotent.
  const std::vector<Promise>& finish(std::int64_t wall_ns);
  const std::vector<Promise>& promises() const { return promises_; }
  /// The paper's band: no broken record, every applicable current (not superseded) record
  /// held, and one at least.
  bool all_held() const;
  /// The operational level: no record lost (and one applicable record checked at least).
  bool none_lost() const;

  std::uint64_t deadline_misses(const std::string& topic) const;
  std::uint64_t deadline_misses(const std::string& topic, const std::string& writer) const;
  /// Misses of `topic` whose cause was `cause` (kHostTiming, kNetwork, kNone: never resumed).
  std::uint64_t deadline_misses(const std::string& topic, Cause cause) const;
  /// Deadline misses in the senders' own publish times on `topic`: floor(gap / period) for
  /// each two consecutive samples of one writer published more than a period apart. Decided by
  /// header times alone, so every receiver that got those samples counts the same.
  std::uint64_t late_sender_misses(const std::string& topic) const;
  const std::vector<MissEpisode>& miss_episodes() const { return episodes_; }
  /// Per-link latency: "state", "truth", "estimate", "command", "reference" (this receiver's
  /// arrival), "state_to_command", "state_to_estimate" (header times), "loop" (the plant's
  /// applied_command_age), "plant_loop" (the plant's reports: see report()).
  const std::map<std::string, stats::LatencyHistogram>& latency() const { return latency_; }
  std::uint64_t unmatched_estimates() const { return unmatched_estimates_; }
  std::uint64_t samples(const std::string& topic) const;
  const MonitorConfig& config() const { return config_; }

  /// The JSON report (schema in components/monitor/node.h). Call finish() first.
  nlohmann::json report(std::int64_t wall_ns) const;

 private:
  struct WriterAccount {
    std::uint64_t misses = 0;
    std::uint64_t late_sender_misses = 0;
    std::optional<std::uint64_t> last_seq;   ///< header.seq of its newest sample
    std::int64_t last_publish_ns = 0;        ///< and its publish time
    std::uint64_t host_misses = 0, network_misses = 0;
    std::int64_t last_sample_ns = 0;
    std::int64_t last_miss_ns = 0;
    std::optional<std::uint64_t> open_alarm;  ///< alarm_id of the open DEADLINE_MISS episode
    Cause last_cause = Cause::kNone;          ///< of the latest gap that ended
    std::uint64_t episode_misses = 0;
    bool recovering = false;            ///< a sample arrived after the episode's last miss
    std::int64_t recovering_since_ns = 0;
  };
  struct TopicAccount {
    std::uint64_t samples = 0;
    std::uint64_t misses = 0;
    std::string last_writer;
    std::int64_t first_sample_ns = 0;
    std::int64_t last_sample_ns = 0;
    std::int64_t last_publish_ns = 0;
    double last_sim_time = 0.0;
    std::uint64_t gap_misses_counted = 0;  ///< misses already counted for the open gap
    std::uint64_t dds_events = 0;          ///< DDS deadline callbacks (comparison only)
    std::uint64_t host_misses = 0, network_misses = 0;
    std::uint64_t late_sender_misses = 0;
    std::optional<std::size_t> gap_alarm;  ///< index in alarms_ of the alarm the open gap raised
    std::optional<std::uint64_t> start_alarm;
    std::map<std::string, WriterAccount> writers;
  };
  struct Filter {  ///< sliding minimum over sim time (monotonic deque)
    std::deque<std::pair<double, double>> q;  // (t, value), values increasing from the front
    double push(double t, double v, double span);
    void clear() { q.clear(); }
  };
  struct Open {  ///< the open record of one subject kind
    std::optional<std::size_t> index;  ///< into promises_
    Filter filter;
  };

  void sample_seen(const std::string& topic, const Meta& m);
  void clear_episode(const std::string& topic, const std::string& writer, WriterAccount& wa,
                     std::int64_t wall_ns, const char* why);
  void add_miss(TopicAccount& topic_account, const std::string& topic, const std::string& writer,
                std::uint64_t count, std::int64_t wall_ns);
  /// The gap that just ended (or the run's end: resumed = false) gets its cause.
  void end_gap(TopicAccount& ta, const std::string& topic, std::int64_t wall_ns, std::int64_t publish_ns,
               bool resumed);
  /// False for a sample of an older epoch (counted); a newer epoch closes the open promises
  /// and clears every per-epoch buffer first.
  bool accept_epoch(std::uint32_t epoch);
  std::size_t open_promise(Promise p);
  void close(Open& open, bool superseded);
  /// `publish_ns`: the checked sample's publish time (the end of its cause window).
  void check(Open& open, double t, double value, std::int64_t publish_ns, double persistence);
  void check_estimate(const EstimateSample& e, const std::vector<double>& delta);
  /// The cause over the window ending at the senders' time `publish_ns` (sim time `t`).
  /// If the plant had applied no command for over a deadline by then, the window ends when it
  /// applied its last one instead.
  Cause attribute(double t, std::int64_t publish_ns, double persistence, std::string* why) const;
  Cause attribute_window(double t, std::int64_t publish_ns, double persistence, std::string* why) const;
  /// A broken check whose cause waits for the evidence published before it (see the file
  /// comment): the promise (index into promises_), what to append to its detail, the alarm.
  struct PendingCause {
    std::size_t promise = 0;
    bool lost = false;         ///< the operational level's alarm, not the band's
    double t = 0.0;            ///< sim time of the check
    std::int64_t publish_ns = 0;
    double persistence = 0.0;
    double value = 0.0, bound = 0.0;
    std::string detail;        ///< the detail, less its "cause ..." part
  };
  /// Every sample published up to `publish_ns` that is still to come has come (see the file
  /// comment), or kCauseSettle_s of later samples passed.
  bool evidence_complete(std::int64_t publish_ns) const;
  /// Decides the causes whose evidence is complete (all of them with `force`).
  void settle_causes(bool force);
  void settle(const PendingCause& pc);
  static constexpr double kCauseSettle_s = 0.05;
  struct SettleAfter {  ///< settles what a sample completed, however its handler returns
    Monitor* m;
    ~SettleAfter() { m->settle_causes(false); }
  };
  void promise_alarm(const Promise& p, double value, double bound, double t, std::int64_t wall_ns);
  void raise(Alarm a);
  std::int64_t wall_of(const Meta& m) const { return m.receive_ns != 0 ? m.receive_ns : m.publish_ns; }
  /// Into the link's histogram, and for a cause link into its window at `publish_ns`.
  void add_latency(const std::string& link, double seconds, std::int64_t publish_ns);

  static constexpr std::size_t kMaxPending = 1024;
  static constexpr std::size_t kMaxEpisodes = 10000;
  std::uint64_t episodes_dropped_ = 0;

  MonitorConfig config_;
  std::int64_t start_ns_;
  std::int64_t last_wall_ns_;
  bool finished_ = false;
  bool watchdog_fired_ = false;
  std::vector<std::string> watchdog_missing_;
  std::vector<std::string> started_late_;
  std::uint64_t next_alarm_id_ = 0;
  std::uint64_t unmatched_states_ = 0;
  std::uint64_t stale_epoch_samples_ = 0;
  std::string observer_writer_ = "observer";

  std::map<std::string, TopicAccount> topics_;
  std::map<std::string, stats::LatencyHistogram> latency_;
  // Cause evidence, keyed by the senders' publish times (s).
  std::map<std::string, WindowSeries> latency_window_;  // loop links (kCauseLinks)
  WindowSeries late_sender_window_;                     // value = misses in a sender's own times
  WindowSeries stale_command_window_;                   // 1 per state whose command was too old
  std::deque<PendingCause> pending_causes_;
  std::int64_t newest_publish_ns_ = 0;                  // of any sample
  double control_period_s_ = 0.0;                       // state sim-time step (consecutive seqs)
  std::optional<std::pair<std::uint64_t, double>> last_state_;  // (seq, sim time)
  // The plant's last state this epoch that had an applied command: (publish ns, sim s).
  std::optional<std::pair<std::int64_t, double>> last_applied_;
  /// The loop stopped (states with no applied command after some had one): the cause over the
  /// window ending at its last applied command, decided once that evidence is complete.
  struct LoopStop {
    std::int64_t publish_ns = 0;
    double t = 0.0;
    bool settled = false;
    Cause cause = Cause::kNone;
    std::string why;
  };
  std::optional<LoopStop> loop_stop_;
  std::vector<MissEpisode> episodes_;
  std::map<std::string, std::uint64_t> unresolved_misses_;  // topic -> misses of silences never resumed
  WindowSeries rate_window_;                            // sim s, ||d delta / dt||
  WindowSeries saturation_window_;                      // sim s, 1 when saturated
  PlantLoopReport plant_loop_{};
  std::uint64_t plant_loop_reports_ = 0;
  double plant_loop_max_ = 0.0;

  std::optional<std::uint32_t> epoch_;
  double latest_sim_time_ = 0.0;
  // State publish times by seq (for state_to_command / state_to_estimate), this epoch.
  static constexpr std::size_t kRing = 4096;
  std::vector<std::int64_t> state_publish_ns_;
  std::vector<std::uint64_t> state_publish_seq_;
  // Truth by seq, this epoch.
  std::vector<std::vector<double>> truth_delta_;
  std::vector<std::uint64_t> truth_seq_;
  std::optional<TruthSample> last_truth_;
  bool truth_seen_in_epoch_ = false;
  std::uint64_t newest_truth_seq_ = 0;
  std::vector<EstimateSample> pending_estimates_;
  /// state_to_estimate / state_to_command of samples that arrived before their state.
  struct PendingLink {
    const char* link;
    std::uint64_t state_seq;
    std::int64_t publish_ns;
  };
  std::vector<PendingLink> pending_links_;
  void state_link(const char* link, std::uint64_t state_seq, std::int64_t publish_ns);
  std::uint64_t unmatched_estimates_ = 0;
  // The reference's segments (in sim time: a new epoch keeps them).
  sim::ReferenceTrack references_;

  struct ConfigAccount {
    ConfigSample sample;
    std::optional<std::uint64_t> compared_with;  ///< the plant fingerprint it was last compared with
    bool matches = true;
    std::vector<config::KeyDifference> differences;
  };
  void compare_configs(std::int64_t wall_ns);
  std::string plant_source_ = "plant";
  std::map<std::string, ConfigAccount> configs_;

  std::optional<ObserverContract> observer_contract_;
  std::optional<ControllerContract> active_contract_;
  Open observer_;
  Open controller_;
  std::vector<Promise> promises_;

  std::vector<Alarm> alarms_;
  std::size_t alarms_taken_ = 0;
};

}  // namespace skyarm::monitor
