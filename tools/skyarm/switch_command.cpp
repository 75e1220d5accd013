/// @file
/// `skyarm switch <controller-id>`: make a running controller the owner of the command stream
/// (hot swap, docs/failover.md), without restarting anything.
///
///   1. Listens to skyarm/controller/status for up to --wait s until <controller-id> has
///      published a status. Unknown id: exit 2, listing the ids it saw (law, strength, active).
///   2. Waits (up to 2 s) until its request writer matches one switch reader per controller
///      seen plus the plant's, and 0.3 s more (the topic is reliable but VOLATILE: a reader
///      that has not matched the writer yet drops the request), then publishes a SwitchRequest
///      (request_id = the wall clock in ns) on skyarm/controller/switch and waits (up to 1 s)
///      for every reader's acknowledgement. The named controller raises its
///      OWNERSHIP_STRENGTH to the largest it knows + 1 (components/controller/node.h).
///   3. Waits up to --timeout s for a PlantState with applied_controller == <controller-id>:
///      none -> exit 1 saying what the plant applied instead (or that no state arrived).
///   4. Prints the plant's measurement of the handover (PlantStatus.last_switch_*, published
///      by the plant at the owner change; components/plant/node.h "Owner changes"): switch
///      time (request published -> first applied command of the new owner), the gap between
///      applied commands at the switch, and the command jump ||u_new - u_old|| against the
///      typical step-to-step change (p50, p99). Exit 0.
/// If the controller already owns the command stream, nothing is sent: exit 0, saying so.
///
/// Output (stdout, one line each): `switched to '<id>' ...` and `switch: time=<ms> ms
/// gap=<ms> ms jump=<x> step_change_p50=<x> step_change_p99=<x> from='<id>'` (tests parse it).

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "common/runtime/clock.h"
#include "common/runtime/app.h"
#include "common/runtime/participant.h"
#include "tools/skyarm/commands.h"

namespace skyarm::tools {
namespace {

using Clock = std::chrono::steady_clock;

struct SwitchOptions {
  std::string id;
  runtime::DdsOptions dds;
  double wait_s = 5.0;
  double timeout_s = 5.0;
};

struct Known {
  std::string law;
  int strength = 0;
  bool active = false;
};

Clock::time_point after(double s) {
  return Clock::now() + runtime::from_seconds(s);
}

std::string known_list(const std::map<std::string, Known>& known) {
  if (known.empty()) return "(none)";
  std::ostringstream os;
  bool first = true;
  for (const auto& [id, k] : known) {
    os << (first ? "" : ", ") << "'" << id << "' (" << k.law << ", strength " << k.strength
       << (k.active ? ", active" : ", standby") << ")";
    first = false;
  }
  return os.str();
}

int run_switch(const SwitchOptions& o) {
  using namespace skyarm::runtime;
  if (o.id.empty() || o.id.size() > 64) throw std::invalid_argument("controller id '" + o.id + "': must be 1..64 characters");
  Waker waker;
  Participant participant(o.dds.participant("skyarm-switch"));  // it checks the keystore
  Reader<msg::ControllerStatus> status_reader(participant, ClockMode::kRealtime, &waker, ReaderMode::kQueue);
  Reader<msg::PlantState> state_reader(participant, ClockMode::kRealtime, &waker, ReaderMode::kLatest);
  Reader<msg::PlantStatus> plant_status_reader(participant, ClockMode::kRealtime, &waker, ReaderMode::kQueue);
  Writer<msg::SwitchRequest> request_writer(participant, ClockMode::kRealtime, {}, -1, &waker);

  // 1. Which controllers are there?
  std::map<std::string, Known> known;
  std::vector<msg::ControllerStatus> statuses;
  auto poll_statuses = [&] {
    statuses.clear();
    status_reader.take_all(&statuses);
    for (const auto& s : statuses) {
      known[s.controller_id().to_string()] = {s.law().to_string(), s.strength(), s.active()};
    }
  };
  const auto wait_until = after(o.wait_s);
  while (known.count(o.id) == 0 && Clock::now() < wait_until) {
    const auto g = waker.generation();
    poll_statuses();
    if (known.count(o.id)) break;
    waker.wait_for_change(g, std::chrono::milliseconds(50));
  }
  if (known.count(o.id) == 0) {
    std::cerr << "skyarm switch: unknown controller '" << o.id << "': no status from it in " << o.wait_s
              << " s on domain " << o.dds.resolved_domain() << "; known controllers: " << known_list(known) << "\n";
    return 2;
  }

  // The plant's current state (who is applied now, which epoch).
  Received<msg::PlantState> state;
  std::uint64_t state_seen = 0;
  const auto state_until = after(o.wait_s);
  while (!state_reader.take_newer(&state, &state_seen)) {
    if (Clock::now() > state_until) {
      std::cerr << "skyarm switch: no plant state in " << o.wait_s << " s on domain " << o.dds.resolved_domain()
                << " (is the plant running?)\n";
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::string before = state.sample.applied_controller().to_string();
  if (before == o.id) {
    std::cout << "'" << o.id << "' already owns the command stream (t = " << state.sample.header().sim_time()
              << " s): nothing to do\n";
    return 0;
  }

  // 2. Match the controllers' and the plant's switch readers, then publish.
  const int expected = static_cast<int>(known.size()) + 1;
  const auto match_until = after(2.0);
  while (request_writer.matched() < expected && Clock::now() < match_until) {
    poll_statuses();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (request_writer.matched() < expected) {
    std::cerr << "skyarm switch: warning: " << request_writer.matched() << " switch readers matched, expected "
              << expected << " (" << known.size() << " controllers + the plant); sending anyway\n";
  }
  // The writer matching a reader does not mean that reader has matched the writer yet; a
  // VOLATILE reader drops data from a writer it does not know. Give discovery a moment.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  msg::SwitchRequest request;
  const std::uint64_t request_id = static_cast<std::uint64_t>(wall_ns());
  request.request_id(request_id);
  request.controller_id(o.id);
  request.header().seq(0);
  request.header().epoch(state.sample.header().epoch());
  request.header().sim_time(state.sample.header().sim_time());
  request.header().source_id("skyarm-switch");
  request.header().state_seq(state.sample.header().seq());
  request.header().reference_seq(msg::kNoInput);
  request.header().estimate_seq(msg::kNoInput);
  request.header().command_seq(msg::kNoInput);
  if (!request_writer.write(request)) {
    std::cerr << "skyarm switch: the request could not be written\n";
    return 1;
  }
  const auto sent = Clock::now();
  if (request_writer.native()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0)) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    std::cerr << "skyarm switch: warning: not every switch reader acknowledged the request within 1 s\n";
  }
  std::cerr << "skyarm switch: request " << request_id << " sent: make '" << o.id << "' the owner (now '"
            << before << "', t = " << state.sample.header().sim_time() << " s)\n";

  // 3. Wait for the plant to apply the new owner's commands.
  const auto give_up = after(o.timeout_s);
  bool switched = false;
  while (Clock::now() < give_up) {
    const auto g = waker.generation();
    if (state_reader.take_newer(&state, &state_seen) && state.sample.applied_controller().to_string() == o.id) {
      switched = true;
      break;
    }
    waker.wait_for_change(g, std::chrono::milliseconds(20));
  }
  const double seen_after = std::chrono::duration<double>(Clock::now() - sent).count();
  if (!switched) {
    std::cerr << "skyarm switch: timeout: after " << o.timeout_s << " s the plant still applies '"
              << state.sample.applied_controller().to_string() << "' (state " << state.sample.header().seq()
              << ", t = " << state.sample.header().sim_time() << " s); controllers: " << known_list(known) << "\n";
    return 1;
  }
  std::cout << "switched to '" << o.id << "' at t = " << state.sample.header().sim_time()
            << " s (seen by this tool " << seen_after * 1e3 << " ms after the request)\n";

  // 4. The plant's measurement of this handover.
  std::vector<msg::PlantStatus> ps;
  const auto report_until = after(2.0);
  while (Clock::now() < report_until) {
    const auto g = waker.generation();
    ps.clear();
    plant_status_reader.take_all(&ps);
    for (const auto& s : ps) {
      if (s.last_switch_request_id() != request_id) continue;
      char buf[512];
      std::snprintf(buf, sizeof buf,
                    "switch: time=%.3f ms gap=%.3f ms jump=%.6g step_change_p50=%.6g step_change_p99=%.6g "
                    "from='%s' to='%s'",
                    s.last_switch_time() * 1e3, s.last_switch_gap() * 1e3, s.last_switch_jump(),
                    s.step_change_p50(), s.step_change_p99(), s.last_switch_from().to_string().c_str(),
                    s.last_switch_to().to_string().c_str());
      std::cout << buf << "\n";
      return 0;
    }
    waker.wait_for_change(g, std::chrono::milliseconds(50));
  }
  std::cout << "switch: the plant reported no timing for request " << request_id
            << " (another owner change came first?)\n";
  return 0;
}

}  // namespace

void register_switch_commands(CLI::App& app, int* exit_code) {
  auto o = std::make_shared<SwitchOptions>();
  CLI::App* cmd = app.add_subcommand(
      "switch",
      "Make a running controller the owner of the command stream (raises its ownership strength), "
      "wait until the plant applies its commands and print the switch time, gap and command jump "
      "the plant measured. Unknown controller: exit 2; no takeover within --timeout: exit 1.");
  cmd->add_option("CONTROLLER_ID", o->id, "controller id, as in ControllerStatus (e.g. controller/pt-aftsmc)")
      ->required();
  runtime::add_dds_options(*cmd, &o->dds);
  cmd->add_option("--wait", o->wait_s, "s to wait for the controller's status (and a plant state)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--timeout", o->timeout_s, "s to wait for the plant to apply the new owner's commands")
      ->check(CLI::PositiveNumber);
  cmd->callback([o, exit_code] { *exit_code = run_switch(*o); });
}

}  // namespace skyarm::tools
