// Realtime execution options (common/runtime/scheduling.h): parsing, validation, the strict
// config section, and what apply_scheduling() really does to a thread and its children.
#include <sched.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "common/config/config_error.h"
#include "common/config/yaml_reader.h"
#include "common/runtime/scheduling.h"

namespace skyarm::runtime {
namespace {

std::string write_config(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(Scheduling, CpuListsParseRangesAndRejectGarbageNamingTheFlag) {
  EXPECT_EQ(SchedulingOptions::parse_cpus("1", "--cpus"), (std::vector<int>{1}));
  EXPECT_EQ(SchedulingOptions::parse_cpus("0,2-4", "--cpus"), (std::vector<int>{0, 2, 3, 4}));
  EXPECT_TRUE(SchedulingOptions::parse_cpus("", "--cpus").empty());
  for (const char* bad : {"a", "1,", "3-1", "-1", "1-x", "99999"}) {
    try {
      SchedulingOptions::parse_cpus(bad, "--cpus");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--cpus"), std::string::npos) << e.what();
    }
  }
}

TEST(Scheduling, ConfigSectionIsStrictAndOptional) {
  const auto none = SchedulingOptions::from_config(write_config("none", "plant:\n  duration: 1\n"));
  EXPECT_EQ(none.policy, SchedPolicy::kOther);
  EXPECT_FALSE(none.lock_memory);

  const auto rt = SchedulingOptions::from_config(
      write_config("rt", "scheduling:\n  policy: fifo\n  priority: 42\n  lock_memory: true\n  cpus: [1, 0]\n"));
  EXPECT_EQ(rt.policy, SchedPolicy::kFifo);
  EXPECT_EQ(rt.priority, 42);
  EXPECT_TRUE(rt.lock_memory);
  EXPECT_EQ(rt.cpus, (std::vector<int>{1, 0}));
  EXPECT_EQ(rt.describe(), "SCHED_FIFO 42, memory locked, CPUs 1,0");
  EXPECT_EQ(rt.dds_priority, 0);  // absent: Fast DDS's threads inherit the priority

  const auto ev = SchedulingOptions::from_config(
      write_config("ev", "scheduling:\n  policy: fifo\n  priority: 50\n  dds_priority: 40\n"));
  EXPECT_EQ(ev.dds_priority, 40);
  EXPECT_EQ(ev.describe(), "SCHED_FIFO 50 (Fast DDS threads 40), memory not locked, every CPU");

  const std::pair<const char*, const char*> bad[] = {
      {"scheduling:\n  policy: deadline\n", "scheduling.policy"},
      {"scheduling:\n  policy: fifo\n", "scheduling"},  // priority 0 with fifo
      {"scheduling:\n  policy: rr\n  priority: 100\n", "scheduling.priority"},
      {"scheduling:\n  cpus: [a]\n", "scheduling.cpus[0]"},
      {"scheduling:\n  cpus: 1\n", "scheduling.cpus"},
      {"scheduling:\n  nice: 3\n", "scheduling.nice"},
      {"scheduling:\n  policy: fifo\n  priority: 5\n  dds_priority: 100\n", "scheduling.dds_priority"},
      {"scheduling:\n  dds_priority: -1\n", "scheduling.dds_priority"},
      {"scheduling: fifo\n", "scheduling"},
  };
  for (const auto& [text, key] : bad) {
    try {
      SchedulingOptions::from_config(write_config("bad", text));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << text << " -> " << e.what();
    }
  }
}

TEST(Scheduling, EveryComponentConfigAcceptsTheCommonSection) {
  const std::string path = write_config("component", "scheduling:\n  policy: other\nplant:\n  duration: 1\n");
  config::YamlReader r(path);
  auto p = r.section("plant");
  double d = 0;
  p.number("duration", &d);
  p.finish();
  EXPECT_NO_THROW(r.finish());
  // Only at the root: a nested 'scheduling' is still an unknown key.
  config::YamlReader nested(write_config("nested", "plant:\n  scheduling: 1\n"));
  auto q = nested.section("plant");
  EXPECT_THROW(q.finish(), config::ConfigError);
}

// A thread that applies FIFO gets it, and a thread it creates afterwards inherits it (this is how
// Fast DDS's threads get the component's priority). Without the privilege it is refused with
// the reason and the thread stays SCHED_OTHER.
TEST(Scheduling, ApplyIsInheritedByLaterThreadsOrRefusedWithAReason) {
  SchedulingOptions o;
  o.policy = SchedPolicy::kFifo;
  o.priority = 1;
  SchedulingResult result;
  int policy_in_thread = -1, policy_in_child = -1;
  std::thread t([&] {
    result = apply_scheduling(o);
    policy_in_thread = sched_getscheduler(0);
    std::thread child([&] { policy_in_child = sched_getscheduler(0); });
    child.join();
  });
  t.join();
  if (result.refused.empty()) {
    EXPECT_EQ(result.applied.policy, SchedPolicy::kFifo);
    EXPECT_EQ(policy_in_thread, SCHED_FIFO);
    EXPECT_EQ(policy_in_child, SCHED_FIFO);
    EXPECT_NE(applied_scheduling().find("SCHED_FIFO 1"), std::string::npos) << applied_scheduling();
    // The kernel's realtime throttling is named with it (on or off, as /proc says).
    EXPECT_NE(applied_scheduling().find("; kernel RT throttling "), std::string::npos) << applied_scheduling();
  } else {
    EXPECT_EQ(result.applied.policy, SchedPolicy::kOther);
    EXPECT_EQ(policy_in_thread, SCHED_OTHER);
    EXPECT_NE(result.refused[0].find("RLIMIT_RTPRIO"), std::string::npos) << result.refused[0];
    EXPECT_NE(applied_scheduling().find("refused"), std::string::npos) << applied_scheduling();
  }
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);  // the test's own thread is untouched
}

// At the end of a run every thread of the process, the ones created while realtime too, goes
// back to SCHED_OTHER (a component's teardown must not starve the processes still recording).
TEST(Scheduling, LeavingRealtimePutsEveryThreadBackToOther) {
  SchedulingOptions o;
  o.policy = SchedPolicy::kFifo;
  o.priority = 1;
  SchedulingResult result;
  std::mutex m;
  std::condition_variable cv;
  bool left = false;
  int worker_before = -1, worker_after = -1, main_after = -1;
  std::thread t([&] {
    result = apply_scheduling(o);
    std::thread worker([&] {  // like a Fast DDS thread: created under the realtime policy
      worker_before = sched_getscheduler(0);
      std::unique_lock<std::mutex> lock(m);
      cv.wait(lock, [&] { return left; });
      worker_after = sched_getscheduler(0);
    });
    while (worker_before < 0) std::this_thread::yield();
    leave_realtime();
    main_after = sched_getscheduler(0);
    {
      std::lock_guard<std::mutex> lock(m);
      left = true;
    }
    cv.notify_all();
    worker.join();
  });
  t.join();
  if (!result.refused.empty()) GTEST_SKIP() << "realtime refused here: " << result.refused[0];
  EXPECT_EQ(worker_before, SCHED_FIFO);
  EXPECT_EQ(main_after, SCHED_OTHER);
  EXPECT_EQ(worker_after, SCHED_OTHER);
  leave_realtime();  // a second call: nothing left to do
}

TEST(Scheduling, AnOfflineCpuIsRefusedNotFatal) {
  SchedulingOptions o;
  o.cpus = {CPU_SETSIZE - 1};
  SchedulingResult result;
  std::thread t([&] { result = apply_scheduling(o); });
  t.join();
  ASSERT_EQ(result.refused.size(), 1u);
  EXPECT_NE(result.refused[0].find("CPU affinity"), std::string::npos) << result.refused[0];
  EXPECT_TRUE(result.applied.cpus.empty());
}

}  // namespace
}  // namespace skyarm::runtime
