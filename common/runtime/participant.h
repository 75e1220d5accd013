#pragma once
/// @file
/// Fast DDS participant, typed writers and readers, all QoS from the XML profiles file.
///
/// Ownership and teardown: a Participant owns its DomainParticipant, one Publisher, one
/// Subscriber and the Topics. Writer<T> / Reader<T> own their DataWriter / DataReader and
/// their own listener, and must be destroyed before the Participant that made them (declare the
/// Participant first in a node so C++ destroys in reverse order). The Participant's destructor
/// deletes subscriber, publisher, topics, then the participant, and if an endpoint was leaked
/// it logs it and deletes the contained entities anyway.
///
/// Errors: every create_* / profile lookup is checked; a failure throws DdsError naming the
/// entity, the topic and the profile (a missing profile is a configuration error: the profiles
/// file is data, and Fast DDS itself ignores XML errors, so we look the profile up explicitly).
///
/// Listeners (Fast DDS runs them on its own threads, with entity locks held): they only copy
/// the newest sample into a latch, bump counters and notify a Waker. Every writer has its own
/// DataWriterListener (works around upstream bug #3423: a deadline writer without a listener of
/// its own segfaults on a miss when a participant listener handles that status).

#include <atomic>
#include <functional>
#include <map>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/core/policy/QosPolicies.hpp>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/Guid.h>

#include "common/netem/netem_config.h"
#include "common/runtime/clock.h"
#include "common/runtime/scheduling.h"
#include "common/runtime/topics.h"
#include "common/runtime/waker.h"

namespace skyarm::runtime {

/// A DDS entity could not be created or configured. Components map it to exit code 1, except
/// a missing profile (ProfileError, exit 2: the profiles file is configuration).
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class ProfileError : public DdsError {
 public:
  using DdsError::DdsError;
};

struct ParticipantOptions {
  std::string profiles_file;  ///< Fast DDS XML profiles (deploy/qos/skyarm_profiles.xml)
  std::string participant_profile = profile::kParticipant;
  int domain_id = 0;          ///< 0..232
  std::string name;           ///< participant name = component id ("plant", "controller/a")
  /// Latency injection (common/netem): if set, the participant sends through the
  /// netem-decorated UDPv4 transport only (applied to the profile's QoS before customize_qos)
  /// and every Writer/Reader it makes has data sharing off, so that same-host samples cannot
  /// bypass the transport. nullopt = the profile's transports, untouched.
  std::optional<netem::NetemConfig> netem;
  /// DDS Security (common/runtime/security.h, docs/security.md): a keystore directory; the identity is
  /// chosen by `name`. The constructor checks the keystore first (SecurityError naming the
  /// file, exit 2) and that security is really active after creation (DdsError otherwise).
  /// nullopt = unsecured. A secured participant whose profile uses Fast DDS's builtin
  /// transports (shared memory + UDPv4) runs on UDPv4 only: security turns data sharing off,
  /// and over both builtin transports a same-host reader would get, and decrypt, every sample
  /// twice. A profile with its own transports is kept as it is.
  std::optional<std::string> security_dir;
  /// false: the participant uses no shared memory at all: UDPv4 only (the profile's transports
  /// are replaced, unless `netem` already did) and data sharing off on every Writer/Reader it
  /// makes. For a process that may be killed or stopped while its peers fly on (a controller
  /// kept for failover): Fast DDS 2.9.1 does not recover a lock such a process held in a peer's
  /// shared memory ("Interprocess mutex timeout", docs/decisions.md).
  bool shared_memory = true;
  /// Secured start retry (StartupWait; docs/security.md, "A secured start that stalls"): with
  /// `security_dir` set and this > 0, a startup wait still unmet after this many seconds
  /// throws StartupStalled, and run_component re-creates the component (a new participant, so
  /// a new GUID). 0 = never; ignored unsecured. Set from --startup-retry by CommonOptions.
  double startup_retry_s = 0.0;
  /// Optional last word on the participant QoS loaded from the profile, before creation: the
  /// hook for things a profile cannot express, e.g. a latency-injecting transport decorator
  /// (common/netem) replacing the user transports. Not for QoS that belongs in the profiles file.
  std::function<void(eprosima::fastdds::dds::DomainParticipantQos&)> customize_qos;
};

/// Counters shared by a writer and its listener (atomics: written on DDS threads).
struct WriterCounters {
  std::atomic<int> matched{0};
  std::atomic<std::uint64_t> deadline_missed{0};
  std::atomic<std::uint64_t> liveliness_lost{0};
  std::atomic<std::uint64_t> incompatible_qos{0};
  std::atomic<std::uint32_t> last_incompatible_policy{0};
};

struct ReaderCounters {
  std::atomic<int> matched{0};
  std::atomic<std::uint64_t> received{0};          ///< valid samples taken
  std::atomic<std::uint64_t> deadline_missed{0};   ///< requested deadline misses (all instances)
  std::atomic<std::uint64_t> samples_lost{0};      ///< reported by DDS (best-effort gaps)
  std::atomic<std::uint64_t> samples_rejected{0};  ///< history full (resource limits)
  std::atomic<std::uint64_t> incompatible_qos{0};
  std::atomic<std::uint32_t> last_incompatible_policy{0};
  std::atomic<int> alive_writers{0};               ///< liveliness: writers currently alive
  std::atomic<std::uint64_t> liveliness_lost{0};   ///< alive -> not alive transitions seen
};

/// Name of a QoS policy id (for incompatible-QoS messages).
const char* qos_policy_name(std::uint32_t policy_id);

/// A remote reader or writer as discovery reports it, with the QoS that decides matching
/// (`skyarm topic list` prints them; the bridge and the topic tools wait on them).
struct RemoteEndpoint {
  bool is_writer = false;
  std::string topic;
  std::string type;
  std::string participant;  ///< the remote participant's name ("" until it is known)
  eprosima::fastdds::dds::ReliabilityQosPolicyKind reliability =
      eprosima::fastdds::dds::BEST_EFFORT_RELIABILITY_QOS;
  eprosima::fastdds::dds::DurabilityQosPolicyKind durability =
      eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS;
  eprosima::fastdds::dds::OwnershipQosPolicyKind ownership =
      eprosima::fastdds::dds::SHARED_OWNERSHIP_QOS;
  std::uint32_t strength = 0;   ///< writers: OWNERSHIP_STRENGTH
  double deadline_s = -1.0;     ///< < 0: infinite
  std::string liveliness;       ///< "automatic" | "manual_by_participant" | "manual_by_topic"
  double lease_s = -1.0;        ///< < 0: infinite
};

/// A content filter a reader asks its writers to apply; they evaluate it themselves where they
/// can and send only what passes (Fast DDS 2.9 writer-side filtering, for a writer with an
/// infinite liveliness lease, which every SkyArm writer has). Every runtime::Participant
/// registers SkyArm's filter classes before it creates a writer.
struct ReaderFilter {
  const char* filter_class = nullptr;  ///< nullptr: no filter, the topic itself
  std::string expression;
  std::string suffix;  ///< names the filtered topic: `<topic>/<suffix>`
  /// Every `n`-th sample of each writer (decimate_filter.h); n <= 1: no filter.
  static ReaderFilter every(std::uint32_t n);
  /// The active controller's contract changes, and every `refresh`-th status (contract_filter.h).
  static ReaderFilter contract_changes(std::uint32_t refresh);
};

class Participant {
 public:
  /// Loads the profiles file (once per process), creates the participant from
  /// `participant_profile` with its name set, plus one publisher and one subscriber.
  /// Throws ProfileError (missing file or profile) or DdsError.
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const ParticipantOptions& options() const { return options_; }
  const std::string& name() const { return options_.name; }
  int domain_id() const { return options_.domain_id; }

  /// Registers the type and creates (or reuses) the topic. Throws DdsError.
  eprosima::fastdds::dds::Topic* topic(const char* name, eprosima::fastdds::dds::TypeSupport type);
  /// The topic `name` through `filter` (named `<name>/<filter.suffix>`), created or reused.
  /// Throws DdsError.
  eprosima::fastdds::dds::ContentFilteredTopic* filtered_topic(const char* name,
                                                               eprosima::fastdds::dds::TypeSupport type,
                                                               const ReaderFilter& filter);

  /// QoS of a writer / reader profile, with a clear ProfileError if the profile is missing.
  eprosima::fastdds::dds::DataWriterQos writer_qos(const std::string& profile_name) const;
  eprosima::fastdds::dds::DataReaderQos reader_qos(const std::string& profile_name) const;

  eprosima::fastdds::dds::DomainParticipant* native() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }

  /// Names of the remote participants discovered so far (for "waiting for ..." messages).
  std::vector<std::string> discovered_participants() const;

  /// A remote participant as discovery and (secured) authentication left it.
  struct Peer {
    std::string name;  ///< its participant name, or its GUID prefix if it has none
    std::string guid;  ///< GUID prefix
    bool authorized;   ///< secured: AUTHORIZED_PARTICIPANT reported; unsecured: always true
  };
  /// Every remote participant discovered (or, secured, authorized without a discovery report)
  /// and not removed since, in order of first report.
  std::vector<Peer> peers() const;
  /// This participant's GUID prefix.
  std::string guid() const;
  /// "plant 01.0f.aa.. authorized, reference 01.0f.bb.. NOT authorized" (or "none").
  std::string describe_peers() const;

  /// Remote writers of `topic` known from discovery (the participant listener's
  /// on_publisher_discovery, so no local reader is needed: a relay can tell a topic is live
  /// before it subscribes). Counted whatever their QoS; this participant's own writers are not.
  /// A writer leaves the count when it is removed or its participant is removed or dropped.
  int remote_writers(const std::string& topic) const;

  /// Every remote reader and writer known from discovery now (this participant's own are
  /// not), with its participant's name when that is known.
  std::vector<RemoteEndpoint> endpoints() const;
  /// The remote writers of `topic` known now.
  std::vector<RemoteEndpoint> writers_of(const std::string& topic) const;

  /// Wakes on discovery changes (the startup wait uses it).
  Waker& discovery_waker() { return discovery_waker_; }

 private:
  class DiscoveryListener;
  ParticipantOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::vector<eprosima::fastdds::dds::Topic*> topics_;
  std::vector<eprosima::fastdds::dds::ContentFilteredTopic*> filtered_topics_;
  std::unique_ptr<DiscoveryListener> listener_;
  Waker discovery_waker_;
  mutable std::mutex discovered_mutex_;
  std::vector<std::pair<std::string, std::string>> discovered_;  // (guid prefix, name)
  std::vector<std::string> authorized_;                          // guid prefixes
  std::map<eprosima::fastrtps::rtps::GUID_t, RemoteEndpoint> endpoints_;  // remote readers and writers
};

namespace detail {

class WriterListener : public eprosima::fastdds::dds::DataWriterListener {
 public:
  WriterListener(WriterCounters* counters, Waker* waker) : counters_(counters), waker_(waker) {}
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& s) override;
  void on_offered_deadline_missed(
      eprosima::fastdds::dds::DataWriter*,
      const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& s) override;
  void on_offered_incompatible_qos(
      eprosima::fastdds::dds::DataWriter*,
      const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& s) override;
  void on_liveliness_lost(eprosima::fastdds::dds::DataWriter*,
                          const eprosima::fastdds::dds::LivelinessLostStatus& s) override;

 private:
  WriterCounters* counters_;
  Waker* waker_;
};

/// The deadline a reader checks on its own clock (ns), or 0. A reader profile that requests no
/// DEADLINE of its own, on a topic whose writer profile offers one, counts a miss for every
/// offered period in each gap between two arrivals (its deadline_missed()): what a requested
/// deadline of the offered period would count, measured on the reader's CLOCK_MONOTONIC, except
/// that a silence is counted when it ends. Fast DDS 2.9.1 cancels and restarts a timer on the
/// participant's event thread for every sample a reader with a DEADLINE receives; the shipped
/// profiles keep a requested DEADLINE only on the plant's command reader, whose EXCLUSIVE
/// ownership hands over on it (docs/architecture.md, "Deadlines"; bench/RESULTS.md, "Demo
/// CPU").
std::int64_t arrival_deadline_ns(const Participant& participant,
                                 const eprosima::fastdds::dds::DataReaderQos& reader_qos,
                                 const std::string& writer_profile);

/// Creates a DataWriter from a profile, with `listener` attached for all its statuses.
/// `strength` >= 0 overrides the profile's OWNERSHIP_STRENGTH. Throws DdsError/ProfileError.
eprosima::fastdds::dds::DataWriter* create_writer(Participant& participant, const char* topic_name,
                                                  eprosima::fastdds::dds::TypeSupport type,
                                                  const std::string& profile, int strength,
                                                  eprosima::fastdds::dds::DataWriterListener* l);
/// With a `filter`, the reader reads the topic through it (ReaderFilter), filtered by the
/// writers where they can.
eprosima::fastdds::dds::DataReader* create_reader(Participant& participant, const char* topic_name,
                                                  eprosima::fastdds::dds::TypeSupport type,
                                                  const std::string& profile,
                                                  eprosima::fastdds::dds::DataReaderListener* l,
                                                  const ReaderFilter& filter = {});
void delete_writer(Participant& participant, eprosima::fastdds::dds::DataWriter* w);
void delete_reader(Participant& participant, eprosima::fastdds::dds::DataReader* r);

/// Reader-side status handling shared by every Reader<T>.
void on_reader_matched(ReaderCounters* c, const eprosima::fastdds::dds::SubscriptionMatchedStatus& s);
void on_reader_liveliness(ReaderCounters* c,
                          const eprosima::fastdds::dds::LivelinessChangedStatus& s);

}  // namespace detail

/// Typed writer. `write()` stamps header.publish_time_ns (CLOCK_REALTIME) and nothing else:
/// the component owns seq, epoch, sim_time and the input sequence numbers.
template <class T>
class Writer {
 public:
  /// `profile` empty = Topic<T>::writer_profile(mode). `strength` >= 0 overrides the
  /// profile's OWNERSHIP_STRENGTH (command writers). `waker` (optional) is notified on match
  /// changes.
  Writer(Participant& participant, ClockMode mode, std::string profile = {}, int strength = -1,
         Waker* waker = nullptr)
      : participant_(participant),
        profile_(profile.empty() ? Topic<T>::writer_profile(mode) : std::move(profile)),
        listener_(&counters_, waker) {
    writer_ = detail::create_writer(participant_, Topic<T>::kName,
                                    eprosima::fastdds::dds::TypeSupport(new typename Topic<T>::PubSubType()),
                                    profile_, strength, &listener_);
  }
  ~Writer() { detail::delete_writer(participant_, writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes. Returns false (and counts it) if Fast DDS refused the sample, e.g. a reliable
  /// KEEP_ALL history still full after max_blocking_time. Never throws.
  bool write(T& sample) {
    sample.header().publish_time_ns(wall_ns());
    if (writer_->write(&sample)) {
      ++written_;
      return true;
    }
    ++failed_;
    return false;
  }

  /// Changes OWNERSHIP_STRENGTH at run time (supported on an enabled writer since 2.8).
  bool set_strength(int strength) {
    auto qos = writer_->get_qos();
    qos.ownership_strength().value = static_cast<std::uint32_t>(strength);
    return writer_->set_qos(qos) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  int strength() const { return static_cast<int>(writer_->get_qos().ownership_strength().value); }

  const char* topic_name() const { return Topic<T>::kName; }
  const std::string& profile() const { return profile_; }
  int matched() const { return counters_.matched.load(); }
  std::uint64_t written() const { return written_; }
  std::uint64_t failed() const { return failed_; }
  std::uint64_t deadline_missed() const { return counters_.deadline_missed.load(); }
  std::uint64_t liveliness_lost() const { return counters_.liveliness_lost.load(); }
  const WriterCounters& counters() const { return counters_; }
  eprosima::fastdds::dds::DataWriter* native() const { return writer_; }

 private:
  Participant& participant_;
  std::string profile_;
  WriterCounters counters_;
  detail::WriterListener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::uint64_t written_ = 0;
  std::uint64_t failed_ = 0;
};

/// How a Reader hands samples to the loop.
enum class ReaderMode {
  /// The listener takes every sample and keeps the newest (a latch); the loop copies it.
  kLatest,
  /// The listener only wakes the loop; the loop take()s every queued sample (recorders, and
  /// anything that must not miss a sample). Queue depth = the profile's history.
  kQueue,
};

/// A sample plus when and in what order it arrived.
template <class T>
struct Received {
  T sample;
  std::int64_t receive_ns = 0;  ///< CLOCK_MONOTONIC when the listener took it
  std::uint64_t count = 0;      ///< 1-based arrival number (0 = nothing received yet)
};

template <class T>
class Reader {
 public:
  /// Runs on the Fast DDS thread that delivered a sample, after it is latched: the event-driven
  /// hot path (the observer and the controller compute and publish there).
  using DataHook = std::function<void()>;
  /// Runs on the listener thread for every sample taken (kLatest), before it is latched, with its
  /// arrival time: for a topic several writers share, where the newest sample alone would lose
  /// the others (the controllers' peer statuses). Must be quick; no lock of this Reader is held.
  using SampleHook = std::function<void(const T& sample, std::int64_t receive_ns)>;

  /// `profile` empty = Topic<T>::reader_profile(mode). `waker` is notified on match/liveliness
  /// changes and, unless `on_data` is set, on every sample; it may be shared by several readers.
  /// `on_data` (kLatest only), when set, is called instead of notifying on every sample, on
  /// the listener thread, with no lock of this Reader held: it may take_newer() and write to
  /// other writers, and must be quick (it delays the next delivery on that thread).
  Reader(Participant& participant, ClockMode mode, Waker* waker, ReaderMode reader_mode,
         std::string profile = {}, DataHook on_data = {}, SampleHook on_sample = {})
      : participant_(participant),
        profile_(profile.empty() ? Topic<T>::reader_profile(mode) : std::move(profile)),
        mode_(reader_mode),
        on_data_(std::move(on_data)),
        on_sample_(std::move(on_sample)),
        listener_(this, waker) {
    // Before the reader exists: its listener reads both from the first sample on.
    const auto qos = participant_.reader_qos(profile_);
    arrival_deadline_ns_ = detail::arrival_deadline_ns(participant_, qos, Topic<T>::writer_profile(mode));
    // The loop's samples travel best-effort: the thread that delivers them runs the hot path.
    realtime_delivery_ = qos.reliability().kind == eprosima::fastdds::dds::BEST_EFFORT_RELIABILITY_QOS;
    reader_ = detail::create_reader(participant_, Topic<T>::kName,
                                    eprosima::fastdds::dds::TypeSupport(new typename Topic<T>::PubSubType()),
                                    profile_, &listener_);
  }
  ~Reader() { detail::delete_reader(participant_, reader_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// kLatest: copies the newest sample into `out` if one arrived after `*seen_count` (the
  /// caller's last seen arrival number, updated). Returns false if nothing newer.
  bool take_newer(Received<T>* out, std::uint64_t* seen_count) const {
    std::lock_guard<std::mutex> lock(latch_mutex_);
    if (latch_.count == 0 || latch_.count == *seen_count) return false;
    *out = latch_;  // vectors reuse their capacity: no allocation once sized
    *seen_count = latch_.count;
    return true;
  }

  /// kLatest: copies the newest sample regardless of whether it was seen. False if none yet.
  bool latest(Received<T>* out) const {
    std::lock_guard<std::mutex> lock(latch_mutex_);
    if (latch_.count == 0) return false;
    *out = latch_;
    return true;
  }

  /// kQueue: appends every valid queued sample to `out` (in arrival order); returns how many.
  std::size_t take_all(std::vector<T>* out) {
    std::size_t n = 0;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader_->take_next_sample(&scratch_take_, &info) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      out->push_back(scratch_take_);
      ++n;
    }
    counters_.received += n;
    return n;
  }

  const char* topic_name() const { return Topic<T>::kName; }
  const std::string& profile() const { return profile_; }
  int matched() const { return counters_.matched.load(); }
  std::uint64_t received() const { return counters_.received.load(); }
  /// DDS requested-deadline misses, or (the reader requests none and the writers offer one,
  /// detail::arrival_deadline_ns) the offered periods missed between arrivals.
  std::uint64_t deadline_missed() const { return counters_.deadline_missed.load(); }
  /// The deadline this reader checks on arrival (0: none, or DDS checks it).
  std::int64_t arrival_deadline_ns() const { return arrival_deadline_ns_; }
  const ReaderCounters& counters() const { return counters_; }
  eprosima::fastdds::dds::DataReader* native() const { return reader_; }

 private:
  void note_arrival(std::int64_t now) {
    if (arrival_deadline_ns_ <= 0) return;
    const std::int64_t last = last_arrival_ns_.exchange(now);
    if (last > 0 && now - last > arrival_deadline_ns_) {
      counters_.deadline_missed += static_cast<std::uint64_t>((now - last) / arrival_deadline_ns_);
    }
  }

  class Listener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    Listener(Reader* owner, Waker* waker) : owner_(owner), waker_(waker) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
      if (owner_->realtime_delivery_) raise_delivery_thread();
      owner_->note_arrival(monotonic_ns());
      if (owner_->mode_ == ReaderMode::kLatest) {
        eprosima::fastdds::dds::SampleInfo info;
        std::uint64_t taken = 0;
        while (r->take_next_sample(&owner_->scratch_listener_, &info) ==
               eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
          if (!info.valid_data) continue;
          ++taken;
          const std::int64_t now = monotonic_ns();
          if (owner_->on_sample_) owner_->on_sample_(owner_->scratch_listener_, now);
          std::lock_guard<std::mutex> lock(owner_->latch_mutex_);
          std::swap(owner_->latch_.sample, owner_->scratch_listener_);
          owner_->latch_.receive_ns = now;
          ++owner_->latch_.count;
        }
        owner_->counters_.received += taken;
        if (taken > 0 && owner_->on_data_) {
          owner_->on_data_();
          return;
        }
      }
      if (waker_) waker_->notify();
    }
    void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                 const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      detail::on_reader_matched(&owner_->counters_, s);
      if (waker_) waker_->notify();
    }
    void on_requested_deadline_missed(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override {
      owner_->counters_.deadline_missed += static_cast<std::uint64_t>(s.total_count_change);
      if (waker_) waker_->notify();
    }
    void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::LivelinessChangedStatus& s) override {
      detail::on_reader_liveliness(&owner_->counters_, s);
      if (waker_) waker_->notify();
    }
    void on_sample_lost(eprosima::fastdds::dds::DataReader*,
                        const eprosima::fastdds::dds::SampleLostStatus& s) override {
      owner_->counters_.samples_lost += static_cast<std::uint64_t>(s.total_count_change);
    }
    void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                            const eprosima::fastdds::dds::SampleRejectedStatus& s) override {
      owner_->counters_.samples_rejected += static_cast<std::uint64_t>(s.total_count_change);
    }
    void on_requested_incompatible_qos(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& s) override {
      owner_->counters_.incompatible_qos += static_cast<std::uint64_t>(s.total_count_change);
      owner_->counters_.last_incompatible_policy = s.last_policy_id;
      if (waker_) waker_->notify();
    }

   private:
    Reader* owner_;
    Waker* waker_;
  };

  Participant& participant_;
  std::string profile_;
  ReaderMode mode_;
  DataHook on_data_;
  bool realtime_delivery_ = false;  ///< best-effort profile: raise_delivery_thread() on arrival
  SampleHook on_sample_;
  ReaderCounters counters_;
  mutable std::mutex latch_mutex_;
  Received<T> latch_;
  T scratch_listener_;  // listener thread only
  T scratch_take_;      // loop thread only (kQueue)
  std::int64_t arrival_deadline_ns_ = 0;
  std::atomic<std::int64_t> last_arrival_ns_{0};  // listener threads
  Listener listener_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace skyarm::runtime
