#pragma once
/// @file
/// A lockstep plant process with this test as its only controller (and only state reader):
/// `start_lockstep_plant` writes the plant's config and starts it; `drive_lockstep_plant`
/// answers its states until it exits. Used by the plant fault and lockstep repair tests.

#include <chrono>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/runtime/participant.h"
#include "tests/e2e/lockstep_loop.h"
#include "tests/e2e/process_group.h"

namespace skyarm::testing {

/// Starts the plant (--mode lockstep, the paper's scenario) on `domain` with `config` (YAML
/// text, written to <dir>/plant.yaml); its log is <dir>/plant.log.
inline void start_lockstep_plant(ProcessGroup& group, const std::string& dir, int domain, const std::string& config) {
  const std::string cfg = dir + "/plant.yaml";
  std::ofstream(cfg) << config;
  group.start("plant", lockstep_args("plant", domain, {"--config", cfg}), dir + "/plant.log");
}

/// What the test controller does with a state: false leaves it unanswered, true sends `*u`.
using Answer = std::function<bool(const msg::PlantState& state, std::vector<double>* u)>;

/// Acts as the controller of the group's plant until every process of `group` exited (or 60 s):
/// each received state gets answer()'s command. Returns every state received, in order.
inline std::vector<msg::PlantState> drive_lockstep_plant(ProcessGroup& group, int domain, const Answer& answer) {
  runtime::ParticipantOptions po;
  po.profiles_file = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";
  po.domain_id = domain;
  po.name = "test/controller";
  runtime::Participant participant(po);
  runtime::Waker waker;
  runtime::Reader<msg::PlantState> states(participant, runtime::ClockMode::kLockstep, &waker,
                                          runtime::ReaderMode::kQueue);
  runtime::Writer<msg::ControlCommand> commands(participant, runtime::ClockMode::kLockstep, {}, -1, &waker);
  std::vector<msg::PlantState> got, batch;
  std::uint64_t seq = 0;
  std::vector<double> u(8, 0.0);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!group.wait_all(std::chrono::seconds(0)) && std::chrono::steady_clock::now() < until) {
    const auto g = waker.generation();
    batch.clear();
    states.take_all(&batch);
    for (const auto& s : batch) {
      got.push_back(s);
      if (!answer(s, &u)) continue;
      msg::ControlCommand c;
      c.header().seq(seq++);
      c.header().epoch(s.header().epoch());
      c.header().sim_time(s.header().sim_time());
      c.header().state_seq(s.header().seq());
      c.header().source_id("test/controller");
      c.u(u);
      c.controller_id("test/controller");
      c.law("ftsmc");
      EXPECT_TRUE(commands.write(c)) << "command for state " << s.header().seq();
    }
    if (batch.empty()) waker.wait_for_change(g, std::chrono::milliseconds(20));
  }
  return got;
}

}  // namespace skyarm::testing
