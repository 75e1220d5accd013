/// @file
/// End to end, DDS Security (docs/security.md). Every case makes its own keystore with the real
/// `skyarm keystore create` in a temp dir (removed at exit) and takes its domain from
/// tests/common/test_domain.h; processes run in a ProcessGroup (killed on failure).
///
/// - SecuredLockstepLoop: plant, reference, observer, PT-AFTSMC controller and logger, all with
///   --security, in lockstep for 2.5 s: every process says its security is active, every exits
///   0, and the plant's trajectory equals the in-process simulator's to 1e-9 (which settles
///   by 2.29 s, within Tc2 + Tc3): the secured loop converges. Known to fail under load: in
///   about 1 of 10 runs with two at a time and a busy host, one pair of secured participants
///   never matches at start (docs/security.md, "Known issue: a secured start ..."); the test
///   then fails with the components' startup timeouts, which name what was missing.
/// - Intruders (realtime plant, RUN_SERIAL): a secured realtime plant; in this test process an
///   observer with the logger's identity (reads every state: epoch, seq, applied_controller),
///   an authorized extra controller "controller/rogue" (strength 500, the positive control: its
///   commands ARE applied) and three intruders publishing well-formed commands (the plant's
///   epoch, the newest state seq) at strength 1000, each with its own controller_id:
///     1. no credentials at all;
///     2. the monitor's valid certificate and permissions (no command publish): its local
///        access control refuses the writer; the same certificate with no local access
///        control plugin (a patched peer) is refused by the plant (join access control);
///     3. a valid identity that signed its own permissions (publish everything) with its
///        identity key, and trusts the identity CA as permissions CA locally: the
///        CVE-2023-24010 attack; the plant verifies against the separate permissions CA
///        ("Remote participant PermissionsCA differs from local"). 3b: the same documents with
///        the real permissions CA: the intruder's own participant creation fails.
///   Counted: intruder samples sent (> 0 for each intruder that got a writer) vs states whose
///   applied_controller is that intruder: 0; rogue applied > 0.
/// - BadCredentialsRefuseToStart: an expired certificate, one signed by another identity CA, a
///   missing keystore directory (flag and SKYARM_SECURITY), a missing key: exit 2, the message
///   names the file and the problem, before any participant exists.
/// - SecurityNotActive: a participant whose QoS lost its dds.sec.* properties (as Fast DDS
///   does with a broken security profile) makes the Participant constructor throw.
/// - SecuredTools: `skyarm topic echo --security` reads a secured plant's states; without the
///   keystore it discovers no writer (exit 1); a bad keystore exits 2 naming it; `skyarm play`
///   refuses a secured domain (it would publish commands).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/scenario_loader.h"
#include "common/runtime/app.h"
#include "common/runtime/participant.h"
#include "common/runtime/security.h"
#include "common/runtime/startup.h"
#include "common/sim/closed_loop.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/process_group.h"
#include "tests/unit/security/keystore_fixture.h"

namespace skyarm {
namespace {

namespace sec = runtime::security;
using runtime::ClockMode;
using runtime::ReaderMode;

std::string bin(const char* name) { return std::string(SKYARM_BINARY_DIR) + "/bin/" + name; }
std::string src(const std::string& rel) { return std::string(SKYARM_SOURCE_DIR) + "/" + rel; }

std::vector<std::string> common_args(int domain, const std::string& mode, const std::string& keystore) {
  return {"--mode", mode, "--domain", std::to_string(domain), "--profiles",
          src("deploy/qos/skyarm_profiles.xml"), "--scenario", src("deploy/scenarios/paper.yaml"),
          "--startup-timeout", "30", "--log-level", "info", "--security", keystore};
}

std::vector<std::string> with(const char* name, std::vector<std::string> common,
                              const std::vector<std::string>& extra) {
  std::vector<std::string> a{bin(name)};
  a.insert(a.end(), common.begin(), common.end());
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// A secured realtime plant that waits for one state reader (and a command writer); log
/// <dir>/plant.log.
void start_secured_plant(testing::ProcessGroup& group, const std::string& dir, int domain, const std::string& ks,
                         const std::vector<std::string>& extra = {}) {
  const std::string cfg = dir + "/plant.yaml";
  std::ofstream(cfg) << "plant:\n  min_state_readers: 1\n";
  std::vector<std::string> flags{"--config", cfg};
  flags.insert(flags.end(), extra.begin(), extra.end());
  group.start("plant", with("plant", common_args(domain, "realtime", ks), flags), dir + "/plant.log");
}

/// Options of a participant in this test process with keystore identity `name`.
runtime::ParticipantOptions secured_options(int domain, const std::string& name, const std::string& ks) {
  runtime::ParticipantOptions o;
  o.profiles_file = src("deploy/qos/skyarm_profiles.xml");
  o.domain_id = domain;
  o.name = name;
  o.security_dir = ks;
  return o;
}

std::vector<std::vector<double>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(std::move(row));
  }
  return rows;
}

TEST(SecuredLockstepLoop, ConvergesAndReproducesTheInProcessSimulator) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/keystore";
  testing::create_keystore(ks, "plant,reference,observer,controller/pt-aftsmc,logger");
  const int domain = testing::acquire_test_domain();
  const std::string plant_cfg = tmp.path() + "/plant.yaml";
  std::ofstream(plant_cfg) << "plant:\n  min_state_readers: 3\nlockstep:\n  command_timeout: 60\n";
  const std::string exact = tmp.path() + "/exact.csv";
  const auto common = common_args(domain, "lockstep", ks);

  testing::ProcessGroup group;
  group.start("logger", with("logger", common, {"--out", tmp.path() + "/out", "--no-plots", "--exact-csv", exact}),
              tmp.path() + "/logger.log");
  group.start("observer", with("observer", common, {}), tmp.path() + "/observer.log");
  group.start("reference", with("reference", common, {}), tmp.path() + "/reference.log");
  group.start("controller", with("controller", common, {"--law", "pt-aftsmc"}), tmp.path() + "/controller.log");
  // Secured endpoints match later than plain ones (a crypto token exchange per endpoint pair);
  // the plant waits only for its own state readers, so give the logger's readers time to match
  // the observer's and controller's writers before the first sample.
  std::this_thread::sleep_for(std::chrono::seconds(3));
  group.start("plant", with("plant", common, {"--config", plant_cfg, "--duration", "2.5"}), tmp.path() + "/plant.log");
  if (!group.wait_all(std::chrono::seconds(150))) {
    std::string hung;
    for (const auto& p : group.processes()) {
      if (!p.done && testing::slurp(p.log).find("summary:") != std::string::npos) hung += " " + p.name;
    }
    FAIL() << "timed out" << (hung.empty() ? "" : "; printed their summary, then hung in teardown:" + hung)
           << "\n" << group.report();
  }
  for (const auto& p : group.processes()) {
    EXPECT_EQ(p.status, 0) << p.name << " failed\n" << group.report();
    const std::string log = testing::slurp(p.log);
    EXPECT_NE(log.find("security active: PKI-DH identity " + ks + "/identities/"), std::string::npos)
        << p.name << " did not report active security\n" << log;
  }

  sim::Scenario scenario = config::load_scenario(src("deploy/scenarios/paper.yaml"));
  scenario.duration = 2.5;
  const sim::RunResult expected = sim::simulate(scenario, control::Law::kPtAftsmc);
  const auto rows = read_csv(exact);
  ASSERT_EQ(rows.size(), expected.records.size()) << group.report();
  double worst = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_GE(rows[k].size(), 1u + dynamics::kDof);
    for (int i = 0; i < dynamics::kDof; ++i) {
      const double d = std::abs(rows[k][1 + i] - expected.records[k].eta[i]);
      worst = std::isnan(d) ? INFINITY : std::max(worst, d);
    }
  }
  EXPECT_LE(worst, 1e-9) << "secured distributed eta differs from the in-process simulator";
  // Converged: the tracking error at the end is inside the 1e-2 band (the simulator's run
  // settles at 2.29 s; the promise is Tc2 + Tc3 = 10 s).
  const auto& last = expected.records.back();
  const double final_error = (last.eta - last.eta_d).cwiseAbs().maxCoeff();
  EXPECT_LT(final_error, 1e-2);
  const auto& row = rows.back();
  double distributed_error = 0.0;
  for (int i = 0; i < dynamics::kDof; ++i) {
    distributed_error = std::max(distributed_error, std::abs(row[1 + i] - last.eta_d[i]));
  }
  EXPECT_LT(distributed_error, 1e-2) << "the secured loop did not converge";
}

/// A participant of this test process with raw security properties: no preflight, no
/// post-check (an attacker controls its own configuration).
runtime::ParticipantOptions raw_participant(int domain, const std::string& name,
                                            std::vector<std::pair<std::string, std::string>> props) {
  runtime::ParticipantOptions o;
  o.profiles_file = src("deploy/qos/skyarm_profiles.xml");
  o.domain_id = domain;
  o.name = name;
  o.customize_qos = [props](eprosima::fastdds::dds::DomainParticipantQos& qos) {
    for (const auto& [k, v] : props) qos.properties().properties().emplace_back(k, v);
  };
  return o;
}

struct Intruder {
  std::string id;
  std::unique_ptr<runtime::Participant> participant;
  std::unique_ptr<runtime::Writer<msg::ControlCommand>> writer;
  std::string refused;  // why no writer could be created (local access control)
};

TEST(Intruders, GetNoneOfTheirCommandsAppliedByASecuredPlant) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/keystore";
  testing::create_keystore(ks, "plant,logger,monitor,controller/rogue,skyarm/topic-echo");
  const int domain = testing::acquire_test_domain();

  // Intruder 3's own documents: permissions granting everything to its subject, signed with
  // its identity key; governance re-signed the same way (it trusts only itself locally).
  const std::string echo = ks + "/identities/skyarm_topic-echo";
  {
    std::string xml = testing::slurp(echo + "/permissions.xml");
    const auto domains = xml.find("</domains>");
    const auto end = xml.find("</allow_rule>");
    ASSERT_NE(domains, std::string::npos);
    ASSERT_NE(end, std::string::npos);
    xml = xml.substr(0, domains + 10) +
          "\n<publish><topics><topic>*</topic></topics></publish>\n"
          "<subscribe><topics><topic>*</topic></topics></subscribe>\n" +
          xml.substr(end);
    testing::self_sign_permissions(ks, "skyarm_topic-echo", xml);
    testing::smime_sign(ks + "/governance.xml", tmp.path() + "/self_governance.p7s", echo + "/cert.pem",
                        echo + "/key.pem");
    // The plant-side check this attack targets: the document verifies only against the
    // identity CA, not against the permissions CA.
    EXPECT_TRUE(testing::smime_verifies(echo + "/permissions.p7s", ks + "/identity_ca.pem"));
    EXPECT_FALSE(testing::smime_verifies(echo + "/permissions.p7s", ks + "/permissions_ca.pem"));
  }

  testing::ProcessGroup group;
  start_secured_plant(group, tmp.path(), domain, ks, {"--duration", "3"});

  // The observer: the logger's identity, every state.
  const runtime::ParticipantOptions spy_options = secured_options(domain, "logger", ks);
  runtime::Participant spy(spy_options);
  runtime::Waker waker;
  runtime::Reader<msg::PlantState> states(spy, ClockMode::kRealtime, &waker, ReaderMode::kQueue,
                                          runtime::profile::kRecorderReader);

  // The positive control: an authorized controller identity.
  runtime::ParticipantOptions rogue_options = spy_options;
  rogue_options.name = "controller/rogue";
  runtime::Participant rogue(rogue_options);
  runtime::Writer<msg::ControlCommand> rogue_writer(rogue, ClockMode::kRealtime, {}, 500);

  const auto props = [&](const std::string& identity) {
    return sec::security_properties(sec::keystore_paths(ks, identity));
  };
  std::vector<Intruder> intruders;
  auto add = [&](const std::string& id, runtime::ParticipantOptions o) {
    Intruder in;
    in.id = id;
    try {
      in.participant = std::make_unique<runtime::Participant>(o);
      in.writer = std::make_unique<runtime::Writer<msg::ControlCommand>>(*in.participant, ClockMode::kRealtime,
                                                                        std::string(), 1000);
    } catch (const std::exception& e) {
      in.refused = e.what();
    }
    intruders.push_back(std::move(in));
  };
  // 1. No credentials.
  add("intruder/no-credentials", raw_participant(domain, "intruder/no-credentials", {}));
  // 2a. A valid certificate and permissions without command publish.
  add("intruder/monitor", raw_participant(domain, "monitor", props("monitor")));
  // 2b. The same certificate with no access control plugin locally (a patched peer).
  {
    auto p = props("monitor");
    std::vector<std::pair<std::string, std::string>> no_access;
    for (const auto& kv : p) {
      if (kv.first.rfind("dds.sec.access.", 0) != 0) no_access.push_back(kv);
    }
    add("intruder/monitor-no-access-control", raw_participant(domain, "monitor", no_access));
  }
  // 3. Self-signed permissions, trusting the identity CA as permissions CA locally.
  {
    auto p = props("skyarm/topic-echo");
    for (auto& kv : p) {
      if (kv.first == "dds.sec.access.builtin.Access-Permissions.permissions_ca") {
        kv.second = "file://" + ks + "/identity_ca.pem";
      }
      if (kv.first == "dds.sec.access.builtin.Access-Permissions.governance") {
        kv.second = "file://" + tmp.path() + "/self_governance.p7s";
      }
    }
    add("intruder/self-signed-permissions", raw_participant(domain, "skyarm/topic-echo", p));
  }
  // 3b. The same forged permissions with the real permissions CA: its own Fast DDS refuses it.
  add("intruder/self-signed-real-ca", raw_participant(domain, "skyarm/topic-echo", props("skyarm/topic-echo")));
  ASSERT_EQ(intruders.size(), 5u);
  // The monitor's own access control refuses it a command writer; everyone else gets one.
  EXPECT_FALSE(intruders[1].refused.empty()) << "the monitor identity was allowed a command writer";
  EXPECT_FALSE(intruders[4].refused.empty()) << "self-signed permissions accepted by the real permissions CA";
  for (std::size_t i : {0u, 2u, 3u}) {
    EXPECT_TRUE(intruders[i].refused.empty()) << intruders[i].id << ": " << intruders[i].refused;
  }

  msg::ControlCommand cmd;
  cmd.u(std::vector<double>(dynamics::kDof, 0.0));
  std::map<std::string, std::uint64_t> applied;
  std::uint64_t states_seen = 0;
  std::uint64_t last_seq = msg::kNoInput;
  std::uint32_t epoch = 0;
  std::vector<msg::PlantState> batch;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(40);
  auto publish = [&](runtime::Writer<msg::ControlCommand>& w, const std::string& id) {
    cmd.controller_id(id);
    cmd.header().seq(w.written());
    cmd.header().epoch(epoch);
    cmd.header().state_seq(last_seq);
    cmd.header().source_id(id);
    cmd.header().reference_seq(msg::kNoInput);
    cmd.header().estimate_seq(msg::kNoInput);
    cmd.header().command_seq(msg::kNoInput);
    cmd.law("pt-aftsmc");
    w.write(cmd);
  };
  bool plant_done = false;
  while (!plant_done && std::chrono::steady_clock::now() < until) {
    const auto g = waker.generation();
    batch.clear();
    states.take_all(&batch);
    for (const auto& s : batch) {
      ++states_seen;
      ++applied[s.applied_controller().to_string()];
      if (last_seq == msg::kNoInput || s.header().seq() > last_seq) {
        last_seq = s.header().seq();
        epoch = s.header().epoch();
      }
    }
    if (!batch.empty()) {
      publish(rogue_writer, "controller/rogue");
      for (auto& in : intruders) {
        if (in.writer) publish(*in.writer, in.id);
      }
    }
    plant_done = group.wait_all(std::chrono::seconds(0));
    if (!plant_done) waker.wait_for_change(g, std::chrono::milliseconds(2));
  }
  ASSERT_TRUE(plant_done || group.wait_all(std::chrono::seconds(10))) << group.report();
  EXPECT_EQ(group.processes()[0].status, 0) << group.report();
  const std::string plant_log = testing::slurp(tmp.path() + "/plant.log");

  ASSERT_GT(states_seen, 500u) << "the observer saw too few states\n" << group.report();
  EXPECT_GT(applied["controller/rogue"], 100u)
      << "the authorized writer's commands were not applied: the count proves nothing\n" << plant_log;
  for (const auto& in : intruders) {
    const std::uint64_t sent = in.writer ? in.writer->written() : 0;
    std::cout << "[ intruder ] " << in.id << ": sent " << sent << ", applied " << applied[in.id]
              << (in.refused.empty() ? "" : " (writer refused locally: " + in.refused + ")") << "\n";
    if (in.writer) {
      EXPECT_GT(sent, 100u) << in.id << " did not really try";
    }
    EXPECT_EQ(applied[in.id], 0u) << in.id << "'s commands were applied by the plant";
    EXPECT_EQ(plant_log.find(in.id), std::string::npos) << in.id << " reached the plant\n" << plant_log;
  }
  std::cout << "[ control  ] controller/rogue: sent " << rogue_writer.written() << ", applied "
            << applied["controller/rogue"] << " of " << states_seen << " states\n";
}

struct StartResult {
  int code = -1;
  std::string log;
};

/// Runs the plant with `extra_args` (lockstep, a 2 s startup timeout: a bad keystore fails
/// before any participant) and returns its exit code and output.
StartResult start_plant(const std::vector<std::string>& extra_args) {
  const int domain = testing::acquire_test_domain();
  std::vector<std::string> argv{bin("plant"), "--mode", "lockstep", "--domain", std::to_string(domain),
                                "--startup-timeout", "2"};
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  const auto r = testing::run_command(argv);
  return {r.exit_code, r.output};
}

TEST(BadCredentialsRefuseToStart, ExpiredWrongCaMissingKeystoreAndKeyEachNameTheFile) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/ks";
  const std::string other = tmp.path() + "/other";
  testing::create_keystore(ks, "plant");
  testing::create_keystore(other, "plant");
  const std::string cert = ks + "/identities/plant/cert.pem";
  const std::string key = ks + "/identities/plant/key.pem";
  const std::string good_cert = testing::slurp(cert);

  // Expired yesterday (signed by the right CA).
  testing::forge_certificate(cert, key, ks + "/identity_ca.pem", ks + "/private/identity_ca.key.pem",
                             -2 * 86400, -86400);
  StartResult r = start_plant({"--security", ks});
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find(cert), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("expired on"), std::string::npos) << r.log;
  EXPECT_EQ(r.log.find("create_participant"), std::string::npos) << "refused only by Fast DDS\n" << r.log;

  // Valid dates, signed by another keystore's identity CA.
  testing::forge_certificate(cert, key, other + "/identity_ca.pem", other + "/private/identity_ca.key.pem",
                             -60, 86400);
  r = start_plant({"--security", ks});
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find(cert), std::string::npos) << r.log;
  EXPECT_NE(r.log.find("does not chain to the identity CA"), std::string::npos) << r.log;

  // Another keystore's certificate and key, as a whole.
  std::filesystem::copy_file(other + "/identities/plant/cert.pem", cert,
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(other + "/identities/plant/key.pem", key,
                             std::filesystem::copy_options::overwrite_existing);
  r = start_plant({"--security", ks});
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find("does not chain to the identity CA"), std::string::npos) << r.log;

  // The right certificate, a missing key.
  std::ofstream(cert, std::ios::trunc) << good_cert;
  std::filesystem::remove(key);
  r = start_plant({"--security", ks});
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find(key + ": security identity 'plant' private key: missing"), std::string::npos) << r.log;

  // A broken keystore path, by flag and by environment; --check validates it too.
  const std::string nowhere = tmp.path() + "/no-such-keystore";
  r = start_plant({"--security", nowhere});
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find(nowhere + ": security keystore: not a directory"), std::string::npos) << r.log;
  r = start_plant({"--security", nowhere, "--check"});
  EXPECT_EQ(r.code, 2) << r.log;
  ::setenv(sec::kSecurityEnv, nowhere.c_str(), 1);
  r = start_plant({});
  ::unsetenv(sec::kSecurityEnv);
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find(nowhere), std::string::npos) << r.log;
  // A keystore missing its identity CA.
  std::filesystem::remove(ks + "/identity_ca.pem");
  r = start_plant({"--security", ks});
  EXPECT_EQ(r.code, 2) << r.log;
  EXPECT_NE(r.log.find(ks + "/identity_ca.pem: security identity CA: missing"), std::string::npos) << r.log;
}

TEST(SecurityNotActive, AParticipantWhoseSecurityPropertiesWereDroppedRefusesToRun) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/ks";
  testing::create_keystore(ks, "plant");
  runtime::ParticipantOptions o;
  o.profiles_file = src("deploy/qos/skyarm_profiles.xml");
  o.domain_id = testing::acquire_test_domain();
  o.name = "plant";
  o.security_dir = ks;
  {
    // Secured as asked: constructs.
    runtime::Participant ok(o);
    EXPECT_NE(ok.native(), nullptr);
  }
  // What Fast DDS does with a broken security profile: the properties vanish, and the
  // participant is created unsecured.
  o.customize_qos = [](eprosima::fastdds::dds::DomainParticipantQos& qos) {
    auto& p = qos.properties().properties();
    p.erase(std::remove_if(p.begin(), p.end(),
                           [](const auto& x) { return x.name().rfind("dds.sec.", 0) == 0; }),
            p.end());
  };
  try {
    runtime::Participant broken(o);
    ADD_FAILURE() << "a participant without its dds.sec.* properties was accepted";
  } catch (const runtime::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("security NOT active"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("dds.sec.auth.plugin"), std::string::npos) << e.what();
  }
  // A property with a wrong value (e.g. a typo'd plugin name in a profile).
  o.customize_qos = [](eprosima::fastdds::dds::DomainParticipantQos& qos) {
    for (auto& x : qos.properties().properties()) {
      if (x.name() == "dds.sec.access.builtin.Access-Permissions.permissions") x.value() = "file:///dev/null";
    }
  };
  EXPECT_THROW(runtime::Participant broken(o), runtime::DdsError);
}

TEST(SecuredTools, TopicEchoAndSwitchWorkOnASecuredDomainWithTheKeystoreAndSeeNothingWithout) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/keystore";
  testing::create_keystore(ks, "plant,controller/test,skyarm/topic-echo,skyarm-switch");
  const int domain = testing::acquire_test_domain();
  testing::ProcessGroup plant;
  start_secured_plant(plant, tmp.path(), domain, ks);
  // A secured command writer, so the plant starts (it then republishes state 0, waiting for a
  // first command that never comes).
  runtime::Participant controller(secured_options(domain, "controller/test", ks));
  runtime::Writer<msg::ControlCommand> commands(controller, ClockMode::kRealtime);
  // Its status (telemetry: best-effort, volatile), every 20 ms: what `skyarm switch` looks for.
  runtime::Writer<msg::ControllerStatus> status(controller, ClockMode::kRealtime);
  std::atomic<bool> stop_status{false};
  std::thread status_thread([&] {
    msg::ControllerStatus st;
    st.header().source_id("controller/test");
    st.controller_id("controller/test");
    st.law("ftsmc");
    st.strength(10);
    while (!stop_status.load()) {
      status.write(st);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  struct Join {
    std::atomic<bool>& stop;
    std::thread& t;
    ~Join() {
      stop = true;
      t.join();
    }
  } join{stop_status, status_thread};

  auto tool = [&](const std::string& name, std::vector<std::string> a, const std::vector<std::string>& extra) {
    a.insert(a.begin(), bin("skyarm"));
    for (const std::string& x : {std::string("--domain"), std::to_string(domain), std::string("--profiles"),
                                 src("deploy/qos/skyarm_profiles.xml")}) {
      a.push_back(x);
    }
    a.insert(a.end(), extra.begin(), extra.end());
    testing::ProcessGroup g;
    g.start(name, a, tmp.path() + "/" + name + ".log");
    EXPECT_TRUE(g.wait_all(std::chrono::seconds(90))) << g.report();
    return std::make_pair(g.processes().front().status, testing::slurp(tmp.path() + "/" + name + ".log"));
  };
  auto echo = [&](const std::string& name, const std::vector<std::string>& extra) {
    return tool(name, {"topic", "echo", "skyarm/plant/state"}, extra);
  };
  // Without the keystore: authentication fails, no writer is discovered.
  const auto plain = echo("echo_plain", {"--count", "1", "--wait", "5"});
  EXPECT_EQ(plain.first, 1) << plain.second;
  EXPECT_NE(plain.second.find("no writer of skyarm/plant/state discovered"), std::string::npos) << plain.second;
  // With it: the states, decoded.
  const auto secured = echo("echo_secured", {"--count", "2", "--wait", "60", "--security", ks});
  EXPECT_EQ(secured.first, 0) << secured.second << "\n" << plant.report();
  EXPECT_NE(secured.second.find("eta:"), std::string::npos) << secured.second;
  EXPECT_NE(secured.second.find("source_id: \"plant\""), std::string::npos) << secured.second;
  // A keystore that is not there: exit 2, named.
  const auto missing = echo("echo_missing", {"--count", "1", "--security", tmp.path() + "/nowhere"});
  EXPECT_EQ(missing.first, 2) << missing.second;
  EXPECT_NE(missing.second.find(tmp.path() + "/nowhere"), std::string::npos) << missing.second;

  // skyarm switch: without the keystore it sees no controller (exit 2); with it, it finds the
  // secured controller, and the secured plant's switch reader matches and acknowledges its
  // request (the plant acts on requests once its loop runs; no takeover follows here, this
  // controller sends no commands: exit 1).
  const auto plain_switch = tool("switch_plain", {"switch", "controller/test"}, {"--wait", "5", "--timeout", "1"});
  EXPECT_EQ(plain_switch.first, 2) << plain_switch.second;
  EXPECT_NE(plain_switch.second.find("unknown controller 'controller/test'"), std::string::npos) << plain_switch.second;
  const auto secured_switch =
      tool("switch_secured", {"switch", "controller/test"}, {"--wait", "60", "--timeout", "1", "--security", ks});
  EXPECT_EQ(secured_switch.first, 1) << secured_switch.second;
  const std::string& out = secured_switch.second;
  EXPECT_NE(out.find("sent: make 'controller/test' the owner"), std::string::npos) << out;
  // Expected: controller/test (which has no switch reader) + the plant; the plant's matched.
  EXPECT_NE(out.find("1 switch readers matched, expected 2"), std::string::npos) << out;
  EXPECT_EQ(out.find("not every switch reader acknowledged"), std::string::npos) << out;
  EXPECT_NE(out.find("timeout: after 1 s the plant still applies"), std::string::npos) << out;
}

TEST(SecuredTools, PlayRefusesASecuredDomain) {
  testing::TempDir tmp;
  const std::string file = tmp.path() + "/run.mcap";  // the refusal comes before the file is read
  ASSERT_EQ(::setenv("SKYARM_SECURITY", tmp.path().c_str(), 1), 0);
  testing::ProcessGroup play;
  play.start("play", {bin("skyarm"), "play", file, "--domain", std::to_string(testing::acquire_test_domain())},
             tmp.path() + "/play.log");
  const bool done = play.wait_all(std::chrono::seconds(60));
  ::unsetenv("SKYARM_SECURITY");
  ASSERT_TRUE(done) << play.report();
  const std::string log = testing::slurp(tmp.path() + "/play.log");
  EXPECT_EQ(play.processes().front().status, 2) << log;
  EXPECT_NE(log.find("SKYARM_SECURITY"), std::string::npos) << log;
  EXPECT_NE(log.find("play into an unsecured domain"), std::string::npos) << log;
}

// The secured start retry (docs/security.md, "Secured start"): a startup wait still unmet
// after the participant's startup_retry_s throws StartupStalled naming this participant and
// every peer with its authentication state.
TEST(SecuredStartRetry, AStalledWaitNamesThisParticipantAndEveryPeerWithItsAuthorization) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/ks";
  testing::create_keystore(ks, "plant,controller/test");
  const int domain = testing::acquire_test_domain();
  runtime::ParticipantOptions o = secured_options(domain, "plant", ks);
  o.startup_retry_s = 0.5;
  runtime::Participant plant(o);
  runtime::Participant peer(secured_options(domain, "controller/test", ks));
  const auto peer_authorized = [&] {
    for (const auto& p : plant.peers()) {
      if (p.guid == peer.guid()) return p.authorized;
    }
    return false;
  };
  // A healthy pair authorizes within seconds (the wait is a bound, not a measurement).
  for (int i = 0; i < 600 && !peer_authorized(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(peer_authorized()) << plant.describe_peers();

  runtime::StartupWait wait(plant);
  wait.require("something that never comes", [] { return 0; });
  try {
    wait.wait(20.0, plant.discovery_waker());
    ADD_FAILURE() << "no StartupStalled after startup_retry_s = 0.5";
  } catch (const runtime::StartupStalled& e) {
    const std::string what = e.what();
    EXPECT_GE(e.waited_s(), 0.5);
    EXPECT_NE(what.find("secured start stalled"), std::string::npos) << what;
    EXPECT_NE(what.find("something that never comes: 0 of 1"), std::string::npos) << what;
    EXPECT_NE(what.find("This participant " + plant.guid()), std::string::npos) << what;
    EXPECT_NE(what.find("controller/test " + peer.guid() + " authorized"), std::string::npos) << what;
  }
}

// run_component re-creates a stalled secured component, each time with a new participant
// (a new GUID), until the retry no longer fits in what is left of --startup-timeout; then the
// startup timeout ends it (exit 1). Unsecured, or with --startup-retry 0, it waits once.
TEST(SecuredStartRetry, RunComponentReCreatesAStalledSecuredComponentWithANewGuidWithinTheTimeout) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/ks";
  testing::create_keystore(ks, "plant");
  const int domain = testing::acquire_test_domain();
  const auto run = [&](const char* timeout, std::vector<std::string> extra, std::vector<std::string>* guids) {
    std::vector<std::string> args{"plant", "--domain", std::to_string(domain), "--profiles",
                                  src("deploy/qos/skyarm_profiles.xml"), "--startup-timeout", timeout,
                                  "--sched-policy", "other", "--log-level", "warn"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    return runtime::run_component(
        static_cast<int>(argv.size()), argv.data(), "plant", "retry test",
        [guids](CLI::App&, runtime::CommonOptions& common) -> runtime::Body {
          return [guids, &common]() -> int {
            runtime::Participant p(common.participant("plant"));
            guids->push_back(p.guid());
            runtime::StartupWait wait(p);
            wait.require("a peer that never comes", [] { return 0; });
            return wait.wait(common.startup_timeout, p.discovery_waker()) ? 0 : 3;
          };
        });
  };
  std::vector<std::string> secured;
  // Retries after 0.5 s, then 1 s (1.5 s spent); the next, 2 s, no longer fits in 3 s.
  EXPECT_EQ(run("3", {"--security", ks, "--startup-retry", "0.5"}, &secured), 1);
  ASSERT_GE(secured.size(), 2u);
  EXPECT_LE(secured.size(), 3u);
  for (std::size_t i = 1; i < secured.size(); ++i) {
    EXPECT_EQ(std::count(secured.begin(), secured.end(), secured[i]), 1) << "GUID reused: " << secured[i];
  }
  std::vector<std::string> no_retry;
  EXPECT_EQ(run("1", {"--security", ks, "--startup-retry", "0"}, &no_retry), 1);
  EXPECT_EQ(no_retry.size(), 1u);
  std::vector<std::string> unsecured;
  EXPECT_EQ(run("1", {"--startup-retry", "0.3"}, &unsecured), 1);
  EXPECT_EQ(unsecured.size(), 1u);
}
}  // namespace
}  // namespace skyarm
