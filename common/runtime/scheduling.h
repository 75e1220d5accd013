#pragma once
/// @file
/// Realtime execution of a component: scheduling policy and priority, memory locking, CPU
/// affinity (docs/realtime.md).
///
/// Every component reads a `scheduling` section from its YAML config (a root-level section the
/// common code checks, so every component accepts it) and the flags --sched-policy,
/// --sched-priority, --sched-dds-priority, --lock-memory and --cpus, which override it:
///
///     scheduling:
///       policy: fifo        # other | fifo | rr
///       priority: 60        # 1..99 for fifo/rr; not used with other (a log line says so)
///       dds_priority: 40    # Fast DDS's own threads; 0 (default) = `priority`
///       lock_memory: true   # mlockall(MCL_CURRENT | MCL_FUTURE)
///       cpus: [1]           # CPU affinity; [] = every CPU
///
/// It is applied by runtime::run_component to the main thread before the component creates its
/// DDS participant, so every thread created afterwards (Fast DDS's receive threads, which run
/// the observer's and controller's compute path, its event thread, the plant's timer loop)
/// inherits it. Threads created before (the signal thread) stay SCHED_OTHER.
///
/// Fast DDS's own threads can get a lower priority, `dds_priority`: the participant's event
/// thread, which runs every timer (Fast DDS 2.9.1 restarts a deadline timer on it for every
/// sample a deadline writer writes and a command reader receives: thousands of wake-ups a
/// second), the flow controller's thread (reliable repairs), discovery and the transports'
/// receive threads. At the loop's priority each of the event thread's wake-ups preempted the
/// compute path on the other core. runtime::Participant creates its participant with the
/// calling thread at dds_priority (DdsThreadPriority), so they all inherit it; the readers of
/// the loop's best-effort topics raise the thread that delivers their samples back to
/// `priority` on its first sample (raise_delivery_thread), and data-sharing listeners, created
/// with each reader, have it from the start. Fast DDS 2.9 has no thread settings of its own.
///
/// Where the process may not (no root, RLIMIT_RTPRIO too low, RLIMIT_MEMLOCK too small, a CPU
/// that is not there), one warning line says what was refused and why, and the component runs
/// as it would without it: asking for realtime is never a reason not to fly. What was really
/// applied is in applied_scheduling(), which each component appends to its summary line.

#include <string>
#include <vector>

#include "common/config/yaml_reader.h"

namespace skyarm::runtime {

enum class SchedPolicy { kOther, kFifo, kRoundRobin };

const char* to_string(SchedPolicy p);

struct SchedulingOptions {
  SchedPolicy policy = SchedPolicy::kOther;
  int priority = 0;
  /// Fast DDS's own threads (timers, repairs, discovery), same policy: 1..99, or 0 = `priority`.
  int dds_priority = 0;
  bool lock_memory = false;
  std::vector<int> cpus;  ///< empty = every CPU

  /// Reads the root-level `scheduling` section of a component config (absent = defaults).
  /// Throws config::ConfigError naming the key (unknown policy, priority out of range, ...).
  static SchedulingOptions from_config(const std::string& path);
  /// Parses a CPU list "0,2-3" (flag syntax). Throws std::invalid_argument naming `what`.
  static std::vector<int> parse_cpus(const std::string& text, const std::string& what);
  /// Throws std::invalid_argument if the priority is outside 1..99 for fifo or rr, or
  /// dds_priority outside 0..99.
  void validate() const;
  /// "SCHED_FIFO 60, memory locked, CPUs 1" style text.
  std::string describe() const;
};

/// What apply_scheduling() achieved.
struct SchedulingResult {
  SchedulingOptions requested;
  SchedulingOptions applied;   ///< what is in force (policy falls back to other, ...)
  std::vector<std::string> refused;  ///< one entry per refused part, with the reason
};

/// Applies `options` to the calling thread (and so to every thread it creates later) and to the
/// process's memory. Logs one info line with what is in force, and one warning line if a part
/// was refused. Never throws for a refusal; throws std::invalid_argument for invalid options.
SchedulingResult apply_scheduling(const SchedulingOptions& options);

/// While it lives, the calling thread runs at the dds_priority of the last apply_scheduling(),
/// so that the threads a DDS participant creates inherit it (runtime::Participant); its
/// destructor puts the calling thread back at the process's priority, and applied_scheduling()
/// then names it ("Fast DDS threads SCHED_FIFO 40"). No-op when no realtime policy is in force,
/// or dds_priority is 0 or the process's priority.
class DdsThreadPriority {
 public:
  DdsThreadPriority();
  ~DdsThreadPriority();
  DdsThreadPriority(const DdsThreadPriority&) = delete;
  DdsThreadPriority& operator=(const DdsThreadPriority&) = delete;

 private:
  bool lowered_ = false;
};

/// Puts the calling thread at the process's policy and priority if a participant created it at
/// dds_priority: called by the listeners of the loop's best-effort readers, on the thread that
/// delivers their samples (a transport's receive thread). Once per thread: a thread-local flag
/// afterwards. No-op without a separate dds_priority, and after leave_realtime().
void raise_delivery_thread();

/// Puts every thread of this process back to SCHED_OTHER, when the loop is over: a component's
/// teardown (its DDS participant's deletion can take tens of milliseconds of CPU, more in
/// Fast DDS 2.9.1's bad cases) and its outputs must not starve the lower-priority processes
/// still receiving the run's last samples (the recorder, the monitor). No-op if no realtime
/// policy was applied. Memory stays locked.
void leave_realtime();

/// The result of the last apply_scheduling() of this process as text, for summary lines:
/// "scheduling SCHED_FIFO 60, memory locked, every CPU, Fast DDS threads SCHED_FIFO 40; kernel
/// RT throttling 0.95 of every 1 s" or
/// "scheduling SCHED_OTHER (not requested)". With a realtime policy it names the kernel's
/// realtime throttling (/proc/sys/kernel/sched_rt_runtime_us): realtime threads that saturate
/// the CPUs are all stopped for the rest of each period (docs/realtime.md).
std::string applied_scheduling();

}  // namespace skyarm::runtime
