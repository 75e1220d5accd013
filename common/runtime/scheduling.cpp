#include "common/runtime/scheduling.h"

#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace skyarm::runtime {

const char* to_string(SchedPolicy p) {
  switch (p) {
    case SchedPolicy::kOther: return "other";
    case SchedPolicy::kFifo: return "fifo";
    case SchedPolicy::kRoundRobin: return "rr";
  }
  return "?";
}

namespace {

const char* kernel_name(SchedPolicy p) {
  switch (p) {
    case SchedPolicy::kOther: return "SCHED_OTHER";
    case SchedPolicy::kFifo: return "SCHED_FIFO";
    case SchedPolicy::kRoundRobin: return "SCHED_RR";
  }
  return "?";
}

int kernel_policy(SchedPolicy p) {
  switch (p) {
    case SchedPolicy::kFifo: return SCHED_FIFO;
    case SchedPolicy::kRoundRobin: return SCHED_RR;
    case SchedPolicy::kOther: break;
  }
  return SCHED_OTHER;
}

std::string cpu_list(const std::vector<int>& cpus) {
  std::string s;
  for (std::size_t i = 0; i < cpus.size(); ++i) s += (i ? "," : "") + std::to_string(cpus[i]);
  return s;
}

std::mutex g_mutex;
// applied_scheduling() = g_head + g_dds + g_tail: what apply_scheduling() put in force, Fast
// DDS's threads once a participant was created at dds_priority, then the kernel's throttling
// and any refusal.
std::string g_head = "scheduling SCHED_OTHER (not requested)";
std::string g_dds;
std::string g_tail;
bool g_realtime = false;  // a realtime policy is in force (apply_scheduling)
SchedPolicy g_policy = SchedPolicy::kOther;  // the process's policy in force
int g_priority = 0;                          // and its priority
int g_dds_priority = 0;  // 0: Fast DDS's threads inherit the process's priority

/// The kernel's realtime throttling (/proc/sys/kernel/sched_rt_{runtime,period}_us): "" when
/// unreadable. When the realtime threads saturate the CPUs, the kernel stops all of them for
/// the rest of each period (50 ms of every second by default; docs/realtime.md).
std::string rt_throttling() {
  const auto read_us = [](const char* path) -> std::optional<long long> {
    std::ifstream in(path);
    long long v = 0;
    if (in >> v) return v;
    return std::nullopt;
  };
  const auto runtime_us = read_us("/proc/sys/kernel/sched_rt_runtime_us");
  const auto period_us = read_us("/proc/sys/kernel/sched_rt_period_us");
  if (!runtime_us || !period_us || *period_us <= 0) return "";
  if (*runtime_us < 0) return "kernel RT throttling off";
  char buf[128];
  std::snprintf(buf, sizeof buf, "kernel RT throttling %.3g of every %.3g s", *runtime_us * 1e-6, *period_us * 1e-6);
  return buf;
}

}  // namespace

std::vector<int> SchedulingOptions::parse_cpus(const std::string& text, const std::string& what) {
  std::vector<int> cpus;
  if (text.empty()) return cpus;
  std::vector<std::string> items;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    items.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  auto number = [&](const std::string& s) {
    std::size_t used = 0;
    int v = -1;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || s.empty() || v < 0 || v >= CPU_SETSIZE) {
      throw std::invalid_argument(what + ": '" + s + "' is not a CPU number (0.." +
                                  std::to_string(CPU_SETSIZE - 1) + ") in '" + text + "'");
    }
    return v;
  };
  for (const std::string& item : items) {
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      cpus.push_back(number(item));
      continue;
    }
    const int a = number(item.substr(0, dash)), b = number(item.substr(dash + 1));
    if (a > b) throw std::invalid_argument(what + ": range '" + item + "' runs backwards in '" + text + "'");
    for (int c = a; c <= b; ++c) cpus.push_back(c);
  }
  if (cpus.empty()) throw std::invalid_argument(what + ": no CPU in '" + text + "'");
  return cpus;
}

void SchedulingOptions::validate() const {
  if (policy != SchedPolicy::kOther && (priority < 1 || priority > 99)) {
    throw std::invalid_argument("scheduling: priority " + std::to_string(priority) + " is outside 1..99 for policy " +
                                to_string(policy));
  }
  if (dds_priority < 0 || dds_priority > 99) {
    throw std::invalid_argument("scheduling: dds priority " + std::to_string(dds_priority) +
                                " is outside 1..99 (or 0: the process's priority)");
  }
  for (int c : cpus) {
    if (c < 0 || c >= CPU_SETSIZE) throw std::invalid_argument("scheduling: CPU " + std::to_string(c) + " is invalid");
  }
}

SchedulingOptions SchedulingOptions::from_config(const std::string& path) {
  SchedulingOptions o;
  config::YamlReader root(path);
  auto s = root.section("scheduling");
  std::string policy = to_string(o.policy);
  s.string("policy", &policy, {"other", "fifo", "rr"});
  o.policy = policy == "fifo" ? SchedPolicy::kFifo : policy == "rr" ? SchedPolicy::kRoundRobin : SchedPolicy::kOther;
  s.integer("priority", &o.priority, 0, 99);
  s.integer("dds_priority", &o.dds_priority, 0, 99);
  s.boolean("lock_memory", &o.lock_memory);
  s.integers("cpus", &o.cpus, 0, CPU_SETSIZE - 1);
  s.finish();
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(path, "scheduling", e.what());
  }
  return o;
}

std::string SchedulingOptions::describe() const {
  std::string s = kernel_name(policy);
  if (policy != SchedPolicy::kOther) s += " " + std::to_string(priority);
  if (policy != SchedPolicy::kOther && dds_priority != 0 && dds_priority != priority) {
    s += std::string(" (Fast DDS threads ") + std::to_string(dds_priority) + ")";
  }
  s += lock_memory ? ", memory locked" : ", memory not locked";
  s += cpus.empty() ? ", every CPU" : ", CPUs " + cpu_list(cpus);
  return s;
}

SchedulingResult apply_scheduling(const SchedulingOptions& options) {
  options.validate();
  SchedulingResult r;
  r.requested = options;
  r.applied.policy = SchedPolicy::kOther;

  if (!options.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : options.cpus) CPU_SET(c, &set);
    if (sched_setaffinity(0, sizeof(set), &set) == 0) {
      r.applied.cpus = options.cpus;
    } else {
      r.refused.push_back("CPU affinity " + cpu_list(options.cpus) + ": " + std::strerror(errno) +
                          " (a CPU that is not online?)");
    }
  }
  if (options.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.applied.lock_memory = true;
    } else {
      rlimit lim{};
      getrlimit(RLIMIT_MEMLOCK, &lim);
      r.refused.push_back(std::string("mlockall: ") + std::strerror(errno) + " (RLIMIT_MEMLOCK " +
                          (lim.rlim_cur == RLIM_INFINITY ? std::string("unlimited") : std::to_string(lim.rlim_cur)) +
                          " bytes; run as root or raise it)");
    }
  }
  if (options.policy != SchedPolicy::kOther) {
    sched_param p{};
    p.sched_priority = options.priority;
    if (sched_setscheduler(0, kernel_policy(options.policy), &p) == 0) {
      r.applied.policy = options.policy;
      r.applied.priority = options.priority;
      r.applied.dds_priority = options.dds_priority;
    } else {
      const int err = errno;
      rlimit lim{};
      getrlimit(RLIMIT_RTPRIO, &lim);
      r.refused.push_back(std::string(kernel_name(options.policy)) + " " + std::to_string(options.priority) + ": " +
                          std::strerror(err) + " (needs root or RLIMIT_RTPRIO >= " + std::to_string(options.priority) +
                          ", which is " + std::to_string(lim.rlim_cur) + ")");
    }
  }

  // dds_priority is reported once a participant was created with it (DdsThreadPriority).
  SchedulingOptions in_force = r.applied;
  in_force.dds_priority = 0;
  std::string head = "scheduling " + in_force.describe(), tail;
  if (r.applied.policy != SchedPolicy::kOther) {
    if (const std::string t = rt_throttling(); !t.empty()) tail += "; " + t;
  }
  if (!r.refused.empty()) {
    std::string why;
    for (const auto& x : r.refused) why += (why.empty() ? "" : "; ") + x;
    spdlog::warn("realtime execution refused, running without it: {}", why);
    tail += " (refused: " + why + ")";
  }
  if (options.policy == SchedPolicy::kOther && options.priority != 0) {
    spdlog::info("scheduling: priority {} is not used with policy other (it applies to fifo and rr)",
                 options.priority);
  }
  if (options.policy == SchedPolicy::kOther && options.dds_priority != 0) {
    spdlog::info("scheduling: dds priority {} is not used with policy other (it applies to fifo and rr)",
                 options.dds_priority);
  }
  if (options.policy != SchedPolicy::kOther || options.lock_memory || !options.cpus.empty()) {
    spdlog::info("{}", "scheduling: " + r.applied.describe());
  } else {
    head = "scheduling SCHED_OTHER (not requested)";
    tail.clear();
  }
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_head = head;
    g_tail = tail;
    g_dds.clear();
    g_realtime = r.applied.policy != SchedPolicy::kOther;
    const bool own = g_realtime && r.applied.dds_priority != 0 && r.applied.dds_priority != r.applied.priority;
    g_policy = r.applied.policy;
    g_priority = r.applied.priority;
    g_dds_priority = own ? r.applied.dds_priority : 0;
  }
  return r;
}

void leave_realtime() {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (!g_realtime) return;
    g_realtime = false;
    g_dds_priority = 0;  // a participant created from now on keeps SCHED_OTHER throughout
  }
  // Every thread: Fast DDS's receive and event threads inherited the policy.
  std::error_code ec;
  int moved = 0, failed = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    const pid_t tid = static_cast<pid_t>(std::atoi(entry.path().filename().c_str()));
    if (tid <= 0 || sched_getscheduler(tid) == SCHED_OTHER) continue;
    sched_param p{};
    if (sched_setscheduler(tid, SCHED_OTHER, &p) == 0) ++moved;
    else if (errno != ESRCH) ++failed;  // (a thread that just ended)
  }
  if (failed > 0) spdlog::warn("leaving realtime: {} thread(s) kept their policy: {}", failed, std::strerror(errno));
  spdlog::debug("left realtime: {} thread(s) back to SCHED_OTHER", moved);
}

namespace {

bool set_calling_thread(SchedPolicy policy, int priority) {
  sched_param p{};
  p.sched_priority = priority;
  return sched_setscheduler(0, kernel_policy(policy), &p) == 0;  // Linux: 0 = the calling thread
}

}  // namespace

DdsThreadPriority::DdsThreadPriority() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (!g_realtime || g_dds_priority == 0) return;
  if (!set_calling_thread(g_policy, g_dds_priority)) {
    spdlog::warn("Fast DDS's threads keep the process's priority: {} {} refused: {}", kernel_name(g_policy),
                 g_dds_priority, std::strerror(errno));
    return;
  }
  lowered_ = true;
  g_dds = std::string(", Fast DDS threads ") + kernel_name(g_policy) + " " + std::to_string(g_dds_priority);
}

DdsThreadPriority::~DdsThreadPriority() {
  if (!lowered_) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  // Back up: permitted, the process was allowed this priority (or leave_realtime() ran).
  if (g_realtime && !set_calling_thread(g_policy, g_priority)) {
    spdlog::warn("scheduling: the thread that created the participant stays at priority {}: {}", g_dds_priority,
                 std::strerror(errno));
  }
}

void raise_delivery_thread() {
  thread_local bool raised = false;
  if (raised) return;
  raised = true;
  SchedPolicy policy;
  int priority = 0;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (!g_realtime || g_dds_priority == 0) return;
    policy = g_policy;
    priority = g_priority;
  }
  if (!set_calling_thread(policy, priority)) {
    spdlog::warn("scheduling: a thread delivering the loop's samples stays at the Fast DDS threads' priority: {}",
                 std::strerror(errno));
  }
}

std::string applied_scheduling() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_head + g_dds + g_tail;
}

}  // namespace skyarm::runtime
