// The netem spec string: every field parses to what it says, and every bad field is rejected
// with an error naming the source, the field and the rule.
#include <gtest/gtest.h>

#include <cstdlib>

#include "common/netem/netem_config.h"

namespace skyarm::netem {
namespace {

using namespace std::chrono_literals;

/// The NetemConfigError thrown for `spec`, checked to name `key`, mention `fragment`.
void expect_rejected(const std::string& spec, const std::string& key, const std::string& fragment) {
  try {
    parse_netem_spec(spec, "SKYARM_NETEM");
    ADD_FAILURE() << "accepted: " << spec;
  } catch (const NetemConfigError& e) {
    EXPECT_EQ(e.file(), "SKYARM_NETEM") << spec;
    EXPECT_EQ(e.key(), key) << spec << " -> " << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << spec << " -> " << e.what();
  }
}

TEST(NetemSpec, FullExampleParsesEveryField) {
  const NetemConfig c =
      parse_netem_spec("delay=5ms,jitter=1ms,dist=normal,loss=0.02,dst=127.0.0.1:7412,seed=7,reorder=false,"
                       "limit=64,limit_bytes=65536");
  EXPECT_EQ(c.delay, 5ms);
  EXPECT_EQ(c.jitter, 1ms);
  EXPECT_EQ(c.distribution, JitterDistribution::kNormal);
  EXPECT_DOUBLE_EQ(c.loss, 0.02);
  ASSERT_EQ(c.destinations.size(), 1u);
  EXPECT_EQ(c.destinations[0].to_string(), "127.0.0.1:7412");
  EXPECT_EQ(c.seed, 7u);
  EXPECT_FALSE(c.reorder);
  EXPECT_EQ(c.limit_datagrams, 64u);
  EXPECT_EQ(c.limit_bytes, 65536u);
  EXPECT_TRUE(c.shapes_traffic());
  EXPECT_EQ(describe(c),
            "delay=5ms jitter=1ms dist=normal loss=0.02 dst=[127.0.0.1:7412] reorder=false seed=7 "
            "limit=64 datagrams/65536 bytes");
}

TEST(NetemSpec, EmptySpecIsAPassThroughWithDefaults) {
  const NetemConfig c = parse_netem_spec("");
  EXPECT_FALSE(c.shapes_traffic());
  EXPECT_TRUE(c.destinations.empty());
  EXPECT_EQ(c.seed, kDefaultSeed);
  EXPECT_TRUE(c.reorder);
  EXPECT_NE(describe(c).find("(pass-through)"), std::string::npos);
}

TEST(NetemSpec, DurationsTakeEveryUnitAndFractions) {
  EXPECT_EQ(parse_netem_spec("delay=250us").delay, 250us);
  EXPECT_EQ(parse_netem_spec("delay=0.5ms").delay, 500us);
  EXPECT_EQ(parse_netem_spec("delay=1500ns").delay, 1500ns);
  EXPECT_EQ(parse_netem_spec("delay=2s").delay, 2s);
  EXPECT_EQ(parse_netem_spec("delay=0ms").delay, 0ns);
}

TEST(NetemSpec, LossTakesAFractionOrAPercentage) {
  EXPECT_DOUBLE_EQ(parse_netem_spec("loss=2%").loss, 0.02);
  EXPECT_DOUBLE_EQ(parse_netem_spec("loss=1").loss, 1.0);
  EXPECT_DOUBLE_EQ(parse_netem_spec("loss=0").loss, 0.0);
}

TEST(NetemSpec, DestinationsAccumulateAndMatchAddressPrefixAndPort) {
  const NetemConfig c = parse_netem_spec("delay=1ms,dst=10.0.0.0/24,dst=*:7411,dst=192.168.1.7");
  ASSERT_EQ(c.destinations.size(), 3u);
  EXPECT_EQ(c.destinations[0].to_string(), "10.0.0.0/24");
  EXPECT_EQ(c.destinations[1].to_string(), "*:7411");
  EXPECT_EQ(c.destinations[2].to_string(), "192.168.1.7");
  EXPECT_TRUE(c.applies_to({10, 0, 0, 99}, 1234));
  EXPECT_FALSE(c.applies_to({10, 0, 1, 99}, 1234));
  EXPECT_TRUE(c.applies_to({8, 8, 8, 8}, 7411));
  EXPECT_FALSE(c.applies_to({8, 8, 8, 8}, 7412));
  EXPECT_TRUE(c.applies_to({192, 168, 1, 7}, 1));
  EXPECT_FALSE(c.applies_to({192, 168, 1, 8}, 1));

  const NetemConfig one = parse_netem_spec("delay=1ms,dst=127.0.0.1:7411");
  EXPECT_TRUE(one.applies_to({127, 0, 0, 1}, 7411));
  EXPECT_FALSE(one.applies_to({127, 0, 0, 1}, 7413));
  EXPECT_FALSE(one.applies_to({127, 0, 0, 2}, 7411));
  EXPECT_TRUE(parse_netem_spec("delay=1ms").applies_to({1, 2, 3, 4}, 5));  // no dst: all
  EXPECT_EQ(parse_netem_spec("dst=:7411,delay=1ms").destinations[0].to_string(), "*:7411");
}

TEST(NetemSpec, BadFieldsAreRejectedNamingTheFieldAndTheRule) {
  expect_rejected("delay=5", "delay", "has no unit");
  expect_rejected("delay=5m", "delay", "unknown unit 'm'");
  expect_rejected("delay=-5ms", "delay", "is negative");
  expect_rejected("delay=1.2.3ms", "delay", "not a number");
  expect_rejected("delay=ms", "delay", "not a number");
  expect_rejected("delay=61s", "delay", "60 s maximum");
  expect_rejected("jitter=2ms,delay=1ms", "jitter", "exceeds delay");
  expect_rejected("delay=59s,jitter=2s,dist=normal", "jitter", "60 s maximum");
  expect_rejected("dist=gauss,jitter=1ms,delay=1ms", "dist", "uniform or normal");
  expect_rejected("dist=normal", "dist", "without jitter");
  expect_rejected("loss=1.5", "loss", "[0, 1]");
  expect_rejected("loss=150%", "loss", "[0, 1]");
  expect_rejected("loss=x", "loss", "[0, 1]");
  expect_rejected("dst=127.0.0.1:70000", "dst", "[1, 65535]");
  expect_rejected("dst=127.0.0.1:", "dst", "[1, 65535]");
  expect_rejected("dst=300.0.0.1", "dst", "not an IPv4 address");
  expect_rejected("dst=localhost:7411", "dst", "not an IPv4 address");
  expect_rejected("dst=10.0.0.0/33", "dst", "[1, 32]");
  expect_rejected("dst=*", "dst", "selects nothing");
  expect_rejected("seed=-1", "seed", "unsigned 64-bit");
  expect_rejected("reorder=maybe", "reorder", "true or false");
  // The booleans of every configuration file (config::parse_boolean): no 1/0, no yes/no.
  for (const char* bad : {"reorder=1", "reorder=0", "reorder=yes", "reorder=no", "reorder=on"}) {
    expect_rejected(bad, "reorder", "true or false");
  }
  EXPECT_FALSE(parse_netem_spec("reorder=FALSE").reorder);
  EXPECT_TRUE(parse_netem_spec("reorder=True").reorder);
  expect_rejected("limit=0", "limit", "positive integer");
  expect_rejected("limit_bytes=1k", "limit_bytes", "positive integer");
  expect_rejected("delay=1ms,delay=2ms", "delay", "more than once");
  expect_rejected("latency=1ms", "latency", "unknown field");
  expect_rejected("delay", "delay", "not key=value");
  expect_rejected("delay=", "delay", "empty value");
  expect_rejected("delay=1ms,", "(spec)", "stray comma");
  expect_rejected("delay=1ms, loss=0.1", " loss", "unknown field");
}

TEST(NetemSpec, CommandLineWinsOverTheEnvironmentWhichWinsOverNothing) {
  ::unsetenv(kNetemEnvironmentVariable);
  EXPECT_FALSE(select_netem_config(std::nullopt).has_value());
  ::setenv(kNetemEnvironmentVariable, "", 1);
  EXPECT_FALSE(select_netem_config(std::nullopt).has_value());
  ::setenv(kNetemEnvironmentVariable, "delay=3ms", 1);
  ASSERT_TRUE(select_netem_config(std::nullopt).has_value());
  EXPECT_EQ(select_netem_config(std::nullopt)->delay, 3ms);
  EXPECT_EQ(select_netem_config(std::string("delay=4ms"))->delay, 4ms);
  ::setenv(kNetemEnvironmentVariable, "delay=3", 1);
  try {
    select_netem_config(std::nullopt);
    ADD_FAILURE() << "bad SKYARM_NETEM accepted";
  } catch (const NetemConfigError& e) {
    EXPECT_EQ(e.file(), "SKYARM_NETEM");
    EXPECT_EQ(e.key(), "delay");
  }
  try {
    select_netem_config(std::string("loss=2"));
    ADD_FAILURE() << "bad --netem accepted";
  } catch (const NetemConfigError& e) {
    EXPECT_EQ(e.file(), "--netem");
    EXPECT_EQ(e.key(), "loss");
  }
  ::unsetenv(kNetemEnvironmentVariable);
}

}  // namespace
}  // namespace skyarm::netem
