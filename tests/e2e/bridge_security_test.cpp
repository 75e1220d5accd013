/// @file
/// Bad input to the bridge: flags it refuses (exit 2, naming the flag) and a port it cannot
/// listen on (exit 1, naming address, port and the OS error).
///
/// The bridge's DDS Security identity ("bridge", common/runtime/security.cpp role_permissions):
/// it may subscribe to every topic and publish none. A participant of this process with that
/// identity from a real keystore (`skyarm keystore create`) gets a reader of every topic, and
/// its own access control refuses it a writer of any. That a secured bridge relays a secured
/// loop to a real client is tests/interop/bridge (bridge_e2e_secured).

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/runtime/participant.h"
#include "common/recording/raw_topic.h"
#include "tests/common/test_domain.h"
#include "tests/e2e/process_group.h"
#include "tests/unit/security/keystore_fixture.h"

namespace skyarm {
namespace {

/// Runs the bridge with `args`; returns (exit status, log).
std::pair<int, std::string> run_bridge(const std::vector<std::string>& args) {
  testing::TempDir tmp;
  std::vector<std::string> argv{std::string(SKYARM_BINARY_DIR) + "/bin/bridge", "--domain",
                                std::to_string(testing::acquire_test_domain())};
  argv.insert(argv.end(), args.begin(), args.end());
  testing::ProcessGroup g;
  g.start("bridge", argv, tmp.path() + "/bridge.log");
  EXPECT_TRUE(g.wait_all(std::chrono::seconds(60))) << g.report();
  return {g.processes().front().status, testing::slurp(tmp.path() + "/bridge.log")};
}

TEST(BridgeFlags, BadFlagsExit2NamingTheFlagAndABusyPortExits1NamingIt) {
  for (const auto& [flag, value] : std::vector<std::pair<std::string, std::string>>{
           {"--address", "not-an-address"}, {"--port", "70000"}, {"--scene-rate", "-1"},
           {"--series-rate", "5000"}, {"--relay-rate", "-1"}, {"--max-client-buffer", "10"}}) {
    const auto [status, log] = run_bridge({flag, value, "--check"});
    EXPECT_EQ(status, 2) << flag << " " << value << ":\n" << log;
    EXPECT_NE(log.find(flag), std::string::npos) << log;
  }
  EXPECT_EQ(run_bridge({"--check"}).first, 0);
  // A port someone else listens on.
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(s, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(s, 1), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const std::string port = std::to_string(ntohs(a.sin_port));
  const auto [status, log] = run_bridge({"--port", port});
  ::close(s);
  EXPECT_EQ(status, 1) << log;
  EXPECT_NE(log.find("cannot listen on 127.0.0.1:" + port), std::string::npos) << log;
}

TEST(SecuredBridge, ItsIdentityReadsEveryTopicAndMayPublishNone) {
  testing::TempDir tmp;
  const std::string ks = tmp.path() + "/keystore";
  testing::create_keystore(ks, "bridge");
  runtime::ParticipantOptions o;
  o.profiles_file = std::string(SKYARM_SOURCE_DIR) + "/deploy/qos/skyarm_profiles.xml";
  o.domain_id = testing::acquire_test_domain();
  o.name = "bridge";
  o.security_dir = ks;
  runtime::Participant participant(o);
  for (const auto& t : runtime::kAllTopics) {
    // The profiles the bridge reads with do not matter to access control; the topic does.
    eprosima::fastdds::dds::DataReader* r = nullptr;
    EXPECT_NO_THROW(r = runtime::detail::create_reader(participant, t.name, recording::make_raw_type(t),
                                                       t.realtime_reader, nullptr))
        << t.name;
    if (r) runtime::detail::delete_reader(participant, r);
    eprosima::fastdds::dds::DataWriter* w = nullptr;
    try {
      w = runtime::detail::create_writer(participant, t.name, recording::make_raw_type(t), t.realtime_writer, -1,
                                         nullptr);
    } catch (const std::exception&) {
      w = nullptr;
    }
    EXPECT_EQ(w, nullptr) << "the bridge identity was allowed a writer of " << t.name;
    if (w) runtime::detail::delete_writer(participant, w);
  }
}

}  // namespace
}  // namespace skyarm
