#pragma once
/// @file
/// The guarantee monitor's core (issue 4): plain structs in, verdicts, alarms and a JSON report
/// out. No DDS, no logging, no clock of its own: every input carries its times, so the same
/// code checks a live run (components/monitor feeds it from DDS) and a recording (`skyarm
/// recheck` feeds it samples decoded from an MCAP file).
///
/// What it checks
///   observer promise (paper Theorem 1): ||delta - delta_hat|| <= observer_tolerance for every
///     check at t >= t0 + Tc1 (t0, Tc1, sigma from ObserverStatus). delta comes from the
///     plant's truth topic matched BY SEQUENCE: an estimate computed from state k
///     (estimate.state_seq == k) is compared with truth k (truth.seq == k), so neither the
///     observer's latency nor its skipped states read as an error. When no truth sample has
///     been seen in the epoch, ||S|| (the observer's own residual) is checked instead and the
///     promise's detail says so. An estimate whose truth never arrives is counted unmatched.
///   PT-AFTSMC promise (Theorem 3): ||eta - eta_d(t)|| <= tracking_tolerance for every state at
///     t >= t0 + Tc2 + Tc3 (the ACTIVE controller's ControllerStatus). eta_d(t) comes from the
///     reference topic MATCHED BY TIME: the reference sample nearest to the state's sim time
///     (within max_reference_gap_s), carried to t by its own derivatives, eta_d + eta_dot_d dt
///     + eta_ddot_d dt^2 / 2. (Decision: not the scenario's signal, so the monitor needs no
///     scenario and a recording is self-contained; on the paper's reference the Taylor error
///     over 1 ms is ~1e-9 m.) The state's eta is the plant's, at the plant's sim time: the
///     check is the plant's true tracking error, not the error the controller saw.
///   persistence_s (per promise kind): a check value is the smallest error over the last
///     persistence_s of sim time (a sliding minimum), so a violation must last that long. 0
///     checks every sample raw. A single late timer tick on a loaded host moves the tracking
///     error for a few ms (the paper's reference moves at 20 m/s); a broken loop stays out.
///     worst_after_deadline is the largest checked (filtered) value; the raw maximum is in
///     the detail.
///
/// Verdicts: held (checks after the deadline, none over the tolerance), broken (one was, or the
/// run went past the deadline with nothing checkable after it, e.g. the observer fell silent:
/// latched until re-arm), pending (the deadline was not reached before the run ended or the
/// promise was re-armed), not_checked (a law that promises nothing: FTSMC/AFTSMC get a record
/// of kind = the law, verdict not_checked). A non-finite error (a diverged state or estimate)
/// is checked as kNonFinite (the largest double), so it breaks the promise.
///
/// Re-arm: a promise record is closed and a new one opened when its contract changes: the
/// epoch (a plant reset), the contract's t0, or (controller) the active controller_id. The
/// closed record keeps its verdict (pending if closed before its deadline) and is marked
/// superseded. A record re-armed within window_s of sim time after it was armed, and not
/// broken, is dropped instead: start-up churn (a controller arms at its first state, then
/// re-arms at the takeover of the command stream a step later), not a promise of its own.
///
/// Cause of a broken promise, first match in this order, over the `window_s` before the
/// broken check (wall time of arrival for latency and misses, sim time for the rest):
///   CAUSE_LATENCY            some link's window latency quantile (latency_quantile) exceeds
///                            latency_budget_s, or at least window_misses deadline misses
///   CAUSE_DISTURBANCE_RATE   max ||delta_k - delta_(k-1)|| / (t_k - t_(k-1)) from truth > sigma
///   CAUSE_SATURATION         a state in the window has saturated = true
///   CAUSE_OTHER              none of these
///
/// Deadline accounting: per topic and per writer (the source_id of the samples). Live, DDS
/// reports misses per topic (record_deadline_missed); each is attributed to the writer that
/// last published on that topic. Offline (config infer_deadline_misses), misses are inferred
/// per writer from arrival gaps, floor(gap / period), as DDS counts them (one per period of
/// silence). An episode is one silence of a writer: its first miss raises ALARM_DEADLINE_MISS
/// (further misses of the same silence only count), the writer's next sample starts the
/// recovery, and ALARM_CLEARED follows once samples have flowed for clear_after_s with no miss.
/// A miss during the recovery is a new silence: the old episode is cleared and a new alarm
/// raised at once, so every silence is reported within one deadline period.
///
/// Start watchdog: start_timeout_s after `start_wall_ns`, each required topic without a first
/// sample raises ALARM_START_TIMEOUT (CAUSE_NOT_STARTED); its first sample later clears it.
///
/// Times: `*_ns` are wall-clock ns (CLOCK_REALTIME, same as SampleHeader.publish_time_ns);
/// latencies are differences of them, so across hosts they need synchronised clocks.
/// `sim_time` is the simulation time in s. Samples are fed in arrival order.
///
/// Thread-safety: none; one owner (the monitor's loop, or the recheck tool).

#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/monitor/window_series.h"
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
enum class Cause { kNone, kLatency, kDisturbanceRate, kSaturation, kNotStarted, kOther };
/// Same order as idl AlarmKind / AlarmCause (components/monitor converts by value).
enum class AlarmKind { kDeadlineMiss, kStartTimeout, kPromiseBroken, kCleared };

const char* to_string(Verdict v);   ///< "held" | "broken" | "pending" | "not_checked"
const char* to_string(Cause c);     ///< "none" | "latency" | "disturbance_rate" | "saturation" | "not_started" | "other"
const char* to_string(AlarmKind k); ///< "deadline_miss" | "start_timeout" | "promise_broken" | "cleared"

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
struct ReferenceSample {
  Meta meta;
  std::vector<double> eta_d, eta_dot_d, eta_ddot_d;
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
struct PlantLoopReport {  ///< PlantStatus: the plant's own loop latency (s)
  Meta meta;
  double p50 = 0.0, p99 = 0.0, max = 0.0;
};

struct MonitorConfig {
  double observer_tolerance = 0.01;   ///< on ||delta - delta_hat|| (or ||S||)
  double tracking_tolerance = 0.05;   ///< on ||eta - eta_d||, m and rad mixed (2-norm of 8)
  double observer_persistence_s = 0.0;
  double tracking_persistence_s = 0.0;
  double latency_budget_s = 0.005;    ///< the sweep's output
  double latency_quantile = 0.9;      ///< window quantile compared with the budget
  double window_s = 0.5;              ///< cause attribution window before a broken check
  int window_misses = 1;              ///< deadline misses in the window that mean "latency"
  double start_timeout_s = 5.0;
  std::vector<std::string> required_topics{kStateTopic, kEstimateTopic, kReferenceTopic, kCommandTopic};
  double deadline_period_s = 0.005;   ///< the DEADLINE QoS period (for gap inference and alarms)
  double clear_after_s = 0.05;        ///< samples flowing this long with no miss clear an alarm
  bool infer_deadline_misses = false; ///< offline: misses from arrival gaps, not DDS events
  double max_reference_gap_s = 0.02;  ///< nearest reference sample farther away: no check
  double max_rate_dt_s = 0.02;        ///< truth pairs farther apart give no rate sample
  /// Strict YAML (deploy/config/monitor.yaml, section `monitor`): unknown keys, wrong types,
  /// out-of-range values throw config::ConfigError(file, key, problem).
  static MonitorConfig load(const std::string& path);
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
  double tolerance = 0.0;
  std::optional<double> worst_after_deadline;  ///< largest checked value after the deadline
  double raw_max_after_deadline = 0.0;         ///< largest unfiltered value after the deadline
  stats::LatencyHistogram raw_after_deadline;             ///< distribution of the unfiltered values (p50/p99)
  std::uint64_t checks_after_deadline = 0;
  double last_check_time = -1.0;  ///< sim time of the last check (before or after deadline)
  double armed_at = 0.0;          ///< sim time of the contract sample that armed it
  Verdict verdict = Verdict::kPending;
  Cause cause = Cause::kNone;
  bool applicable = true;   ///< false: a law with no predefined-time promise
  bool superseded = false;  ///< closed by a re-arm
  std::string source;       ///< observer: "truth" or "S"
  std::string detail;
  std::optional<double> margin() const {
    if (!worst_after_deadline) return std::nullopt;
    return tolerance - *worst_after_deadline;
  }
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
  /// DDS's requested-deadline-missed status on `topic`: `count` new misses at `wall_ns`.
  /// Ignored for a topic when infer_deadline_misses is set.
  void record_deadline_missed(const std::string& topic, std::uint64_t count, std::int64_t wall_ns);
  /// Time-driven rules (start watchdog, alarm clearing, gap inference): call regularly (the
  /// node: every loop pass; offline: with each sample's time), and once at the end.
  void tick(std::int64_t wall_ns);

  /// Alarms raised since the last call, in order (the node publishes and logs them).
  std::vector<Alarm> take_new_alarms();
  const std::vector<Alarm>& alarms() const { return alarms_; }

  /// Closes open promises at `wall_ns` (held / pending / not_checked) and returns every
  /// promise record (closed by re-arm and current, in arming order). Idempotent.
  const std::vector<Promise>& finish(std::int64_t wall_ns);
  const std::vector<Promise>& promises() const { return promises_; }
  /// No broken record, every applicable current (not superseded) record held, and one at least.
  bool all_held() const;

  std::uint64_t deadline_misses(const std::string& topic) const;
  std::uint64_t deadline_misses(const std::string& topic, const std::string& writer) const;
  /// Per-link latency: "state", "truth", "estimate", "command", "reference", "state_to_command",
  /// "state_to_estimate" (header times), "plant_loop" (the plant's reports: see report()).
  const std::map<std::string, stats::LatencyHistogram>& latency() const { return latency_; }
  std::uint64_t unmatched_estimates() const { return unmatched_estimates_; }
  std::uint64_t samples(const std::string& topic) const;
  const MonitorConfig& config() const { return config_; }

  /// The JSON report (schema in components/monitor/node.h). Call finish() first.
  nlohmann::json report(std::int64_t wall_ns) const;

 private:
  struct WriterAccount {
    std::uint64_t misses = 0;
    std::int64_t last_sample_ns = 0;
    std::int64_t last_miss_ns = 0;
    std::optional<std::uint64_t> open_alarm;  ///< alarm_id of the open DEADLINE_MISS episode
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
    double last_sim_time = 0.0;
    std::uint64_t gap_misses_counted = 0;  ///< inferred misses already counted for this gap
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
  /// False for a sample of an older epoch (counted); a newer epoch closes the open promises
  /// and clears every per-epoch buffer first.
  bool accept_epoch(std::uint32_t epoch);
  std::size_t open_promise(Promise p);
  void close(Open& open, bool superseded);
  void check(Open& open, double t, double value, std::int64_t wall_ns, double persistence);
  void check_estimate(const EstimateSample& e, const std::vector<double>& delta);
  Cause attribute(double t, std::int64_t wall_ns, double persistence, std::string* why) const;
  void raise(Alarm a);
  std::int64_t wall_of(const Meta& m) const { return m.receive_ns != 0 ? m.receive_ns : m.publish_ns; }
  void add_latency(const std::string& link, double seconds, std::int64_t wall_ns);

  static constexpr std::size_t kMaxPending = 1024;
  static constexpr double kReferenceKeep_s = 1.0;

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
  std::map<std::string, WindowSeries> latency_window_;  // keyed by link, time = wall s
  WindowSeries miss_window_;                            // wall s, value = count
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
  std::uint64_t unmatched_estimates_ = 0;
  // Reference samples of this epoch, by sim time (recent ones).
  std::deque<ReferenceSample> references_;

  std::optional<ObserverContract> observer_contract_;
  std::optional<ControllerContract> active_contract_;
  Open observer_;
  Open controller_;
  std::vector<Promise> promises_;

  std::vector<Alarm> alarms_;
  std::size_t alarms_taken_ = 0;
};

}  // namespace skyarm::monitor
