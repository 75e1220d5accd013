/// @file
/// The DDS Security keystore: what `skyarm keystore create` writes (checked with the openssl
/// command, independently of the code that made it) and the start-up checks of
/// common/runtime/security.h (preflight_identity), including the CVE-2023-24010 forgery.
/// Label unit (runs openssl and the skyarm binary; no DDS participant).

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/runtime/security.h"
#include "common/runtime/topics.h"
#include "tests/e2e/process_group.h"
#include "tests/unit/security/keystore_fixture.h"

namespace skyarm {
namespace {

namespace sec = runtime::security;
namespace topic = runtime::topic;

bool has(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

bool may_publish(const std::string& who, const std::string& t) {
  const auto r = sec::role_permissions(who);
  return has(r.publish, t) || has(r.publish, "*");
}
bool may_subscribe(const std::string& who, const std::string& t) {
  const auto r = sec::role_permissions(who);
  return has(r.subscribe, t) || has(r.subscribe, "*");
}

const std::vector<std::string> kEveryone{"plant",        "reference",     "observer",
                                         "controller/ftsmc", "controller/pt-aftsmc", "logger",
                                         "recorder/2",   "monitor",       "skyarm/topic-echo",
                                         "skyarm-switch"};

TEST(SecurityRoles, EachTopicHasExactlyTheWritersOfTheIoContracts) {
  const std::vector<std::pair<const char*, std::vector<std::string>>> writers{
      {topic::kCommand, {"controller/ftsmc", "controller/pt-aftsmc"}},
      {topic::kControllerStatus, {"controller/ftsmc", "controller/pt-aftsmc"}},
      {topic::kPlantState, {"plant"}},
      {topic::kPlantTruth, {"plant"}},
      {topic::kPlantStatus, {"plant"}},
      {topic::kSimControl, {"plant"}},
      {topic::kEstimate, {"observer"}},
      {topic::kObserverStatus, {"observer"}},
      {topic::kReference, {"reference"}},
      {topic::kMonitorAlarm, {"monitor"}},
      {topic::kSwitch, {"skyarm-switch"}},
      // Every process whose configuration the plant and the monitor check (not the recorders
      // and the tools: they read only).
      {topic::kConfig, {"plant", "reference", "observer", "controller/ftsmc", "controller/pt-aftsmc", "monitor"}},
  };
  ASSERT_EQ(writers.size(), std::size(runtime::kAllTopics));
  for (const auto& [t, allowed] : writers) {
    for (const auto& who : kEveryone) {
      EXPECT_EQ(may_publish(who, t), has(allowed, who)) << who << " publish " << t;
    }
  }
}

TEST(SecurityRoles, ReadersMatchTheIoContracts) {
  // The plant reads commands, sim control and switch requests, nothing it does not use.
  EXPECT_TRUE(may_subscribe("plant", topic::kCommand));
  EXPECT_TRUE(may_subscribe("plant", topic::kSwitch));
  EXPECT_FALSE(may_subscribe("plant", topic::kEstimate));
  EXPECT_FALSE(may_subscribe("plant", topic::kPlantTruth));
  // The observer reads the state only (plus sim control); the reference not even that.
  EXPECT_TRUE(may_subscribe("observer", topic::kPlantState));
  EXPECT_FALSE(may_subscribe("observer", topic::kPlantTruth));
  EXPECT_FALSE(may_subscribe("observer", topic::kCommand));
  EXPECT_FALSE(may_subscribe("reference", topic::kPlantState));
  EXPECT_FALSE(may_subscribe("reference", topic::kEstimate));
  // A controller reads state, estimate, reference, its peers and switch requests, never truth.
  for (const char* t : {topic::kPlantState, topic::kEstimate, topic::kReference,
                        topic::kControllerStatus, topic::kSimControl, topic::kSwitch}) {
    EXPECT_TRUE(may_subscribe("controller/x", t)) << t;
  }
  EXPECT_FALSE(may_subscribe("controller/x", topic::kPlantTruth));
  // Recorders, the monitor and the tools read everything.
  for (const auto& t : runtime::kAllTopics) {
    for (const char* who : {"logger", "recorder", "monitor", "skyarm/topic-echo", "skyarm-switch"}) {
      EXPECT_TRUE(may_subscribe(who, t.name)) << who << " " << t.name;
    }
  }
  EXPECT_THROW(sec::role_permissions("intruder"), std::invalid_argument);
  EXPECT_THROW(sec::role_permissions("controller/a b"), std::invalid_argument);
  EXPECT_THROW(sec::identity_file_name("../plant"), std::invalid_argument);
  EXPECT_EQ(sec::identity_file_name("controller/pt-aftsmc"), "controller_pt-aftsmc");
}

class KeystoreTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new testing::TempDir();
    dir_ = tmp_->path() + "/ks";
    testing::create_keystore(dir_, "plant,controller,observer,logger,monitor,skyarm-switch,bridge", 3);
  }
  static void TearDownTestSuite() { delete tmp_; }
  static std::string id(const std::string& name) {
    return dir_ + "/identities/" + sec::identity_file_name(name);
  }
  static testing::TempDir* tmp_;
  static std::string dir_;
};
testing::TempDir* KeystoreTest::tmp_ = nullptr;
std::string KeystoreTest::dir_;

const std::vector<std::string> kMade{"plant",   "controller/ftsmc", "controller/aftsmc",
                                     "controller/pt-aftsmc", "observer", "logger",
                                     "monitor", "skyarm-switch"};

TEST_F(KeystoreTest, TwoDistinctCasSignTheirOwnFilesOnly) {
  const std::string id_ca = dir_ + "/identity_ca.pem", perm_ca = dir_ + "/permissions_ca.pem";
  const auto fp = [](const std::string& cert) {
    return testing::run_command({"openssl", "x509", "-in", cert, "-noout", "-fingerprint", "-sha256"}).output;
  };
  EXPECT_NE(fp(id_ca), fp(perm_ca));
  // Governance and every permissions file: signed by the permissions CA, not the identity CA.
  EXPECT_TRUE(testing::smime_verifies(dir_ + "/governance.p7s", perm_ca));
  EXPECT_FALSE(testing::smime_verifies(dir_ + "/governance.p7s", id_ca));
  for (const auto& c : kMade) {
    EXPECT_TRUE(testing::smime_verifies(id(c) + "/permissions.p7s", perm_ca)) << c;
    EXPECT_FALSE(testing::smime_verifies(id(c) + "/permissions.p7s", id_ca)) << c;
    // Certificates: signed by the identity CA, not the permissions CA.
    EXPECT_EQ(testing::run_command({"openssl", "verify", "-CAfile", id_ca, id(c) + "/cert.pem"}).exit_code, 0) << c;
    EXPECT_NE(testing::run_command({"openssl", "verify", "-CAfile", perm_ca, id(c) + "/cert.pem"}).exit_code, 0) << c;
    // ECDSA P-256 keys, private to the owner.
    const auto text = testing::run_command({"openssl", "pkey", "-in", id(c) + "/key.pem", "-noout", "-text"}).output;
    EXPECT_NE(text.find("prime256v1"), std::string::npos) << c << text;
    struct stat st {};
    ASSERT_EQ(::stat((id(c) + "/key.pem").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 077, 0u) << c << " key readable by others";
    // The grant names the certificate's subject exactly.
    const auto subject = testing::run_command(
        {"openssl", "x509", "-in", id(c) + "/cert.pem", "-noout", "-subject", "-nameopt", "RFC2253"});
    EXPECT_EQ(subject.output, "subject=" + sec::subject_name(c) + "\n") << c;
    const std::string perms = testing::slurp(id(c) + "/permissions.xml");
    EXPECT_NE(perms.find("<subject_name>" + sec::subject_name(c) + "</subject_name>"), std::string::npos) << c;
    EXPECT_NE(perms.find("<default>DENY</default>"), std::string::npos);
    // What the component itself checks at start.
    EXPECT_NO_THROW(sec::preflight_identity(sec::keystore_paths(dir_, c))) << c;
  }
  // The CA keys are not in the run-time part of the keystore.
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/private/identity_ca.key.pem"));
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/private/permissions_ca.key.pem"));
}

TEST_F(KeystoreTest, PermissionsFilesCarryEachRolesRules) {
  const auto publish_block = [&](const std::string& c) {
    const std::string x = testing::slurp(id(c) + "/permissions.xml");
    const auto a = x.find("<publish>"), b = x.find("</publish>");
    return a == std::string::npos ? std::string() : x.substr(a, b - a);
  };
  const std::string command = std::string("<topic>") + topic::kCommand + "</topic>";
  const std::string state = std::string("<topic>") + topic::kPlantState + "</topic>";
  EXPECT_NE(publish_block("controller/pt-aftsmc").find(command), std::string::npos);
  EXPECT_NE(publish_block("controller/ftsmc").find(command), std::string::npos);
  for (const char* c : {"plant", "observer", "logger", "monitor", "skyarm-switch"}) {
    EXPECT_EQ(publish_block(c).find(command), std::string::npos) << c;
  }
  EXPECT_NE(publish_block("plant").find(state), std::string::npos);
  EXPECT_EQ(publish_block("controller/pt-aftsmc").find(state), std::string::npos);
  EXPECT_EQ(publish_block("logger"), "");  // reads only
  EXPECT_EQ(publish_block("bridge"), "");  // the Foxglove bridge reads only, every topic
  const std::string bridge = testing::slurp(id("bridge") + "/permissions.xml");
  const auto sub = bridge.find("<subscribe>");
  ASSERT_NE(sub, std::string::npos) << bridge;
  EXPECT_NE(bridge.find("<topic>*</topic>", sub), std::string::npos) << bridge;  // every topic
  // The default governance: per-topic (docs/security.md, "Governance per topic").
  const std::string gov = testing::slurp(dir_ + "/governance.xml");
  for (const char* rule : {"<allow_unauthenticated_participants>false", "<enable_join_access_control>true",
                           "<rtps_protection_kind>NONE", "<discovery_protection_kind>SIGN",
                           "<liveliness_protection_kind>SIGN", "<enable_discovery_protection>true",
                           "<enable_liveliness_protection>true", "<topic_expression>*</topic_expression>"}) {
    EXPECT_NE(gov.find(rule), std::string::npos) << rule;
  }
  EXPECT_EQ(gov.find("<data_protection_kind>ENCRYPT"), std::string::npos);  // no payload protection on top
  EXPECT_EQ(gov.find("<enable_read_access_control>false"), std::string::npos);
  EXPECT_EQ(gov.find("<enable_write_access_control>false"), std::string::npos);
  EXPECT_EQ(gov, sec::governance_xml(sec::GovernanceKind::kPerTopic));
}

/// Fast DDS applies the first topic rule that matches: the rule each topic gets.
std::string protection_of(const std::string& topic) {
  for (const auto& r : sec::topic_protections(sec::GovernanceKind::kPerTopic)) {
    if (r.topic_expression == topic || r.topic_expression == "*") return r.metadata + "/" + r.data;
  }
  return "(no rule)";
}

TEST(SecurityGovernance, PerTopicProtectsEveryTopicAsItsThreatModelNeeds) {
  // Not secret, but nobody without the keys may forge or alter it: signed submessages.
  for (const char* t : {topic::kCommand, topic::kSwitch, topic::kSimControl, topic::kControllerStatus,
                        topic::kPlantStatus, topic::kObserverStatus, topic::kMonitorAlarm}) {
    EXPECT_EQ(protection_of(t), "SIGN/NONE") << t;
  }
  // Mission data (where the vehicle is and goes): encrypted submessages.
  for (const char* t : {topic::kPlantState, topic::kEstimate, topic::kReference, topic::kPlantTruth, topic::kConfig}) {
    EXPECT_EQ(protection_of(t), "ENCRYPT/NONE") << t;
  }
  // Every topic has its own rule (none falls through to "*" by accident); "*" comes last
  // and encrypts; nothing is unprotected.
  const auto rules = sec::topic_protections(sec::GovernanceKind::kPerTopic);
  for (const auto& d : runtime::kAllTopics) {
    EXPECT_TRUE(std::any_of(rules.begin(), rules.end(),
                            [&](const auto& r) { return r.topic_expression == d.name; }))
        << d.name;
  }
  ASSERT_FALSE(rules.empty());
  EXPECT_EQ(rules.back().topic_expression, "*");
  EXPECT_EQ(rules.back().metadata, "ENCRYPT");
  for (const auto& r : rules) {
    EXPECT_NE(r.metadata, "NONE") << r.topic_expression;
    // Origin authentication loses samples in Fast DDS 2.9.1 (docs/security.md).
    EXPECT_EQ(r.metadata.find("ORIGIN"), std::string::npos) << r.topic_expression;
    EXPECT_FALSE(r.why.empty()) << r.topic_expression;
  }
  const auto d = sec::domain_protection(sec::GovernanceKind::kPerTopic);
  EXPECT_EQ(d.rtps, "NONE");
  EXPECT_EQ(d.discovery, "SIGN");
  EXPECT_EQ(d.liveliness, "SIGN");
}

TEST(SecurityGovernance, EncryptAllAndKindNames) {
  const std::string gov = sec::governance_xml(sec::GovernanceKind::kEncryptAll);
  for (const char* rule : {"<rtps_protection_kind>ENCRYPT", "<discovery_protection_kind>ENCRYPT",
                           "<liveliness_protection_kind>ENCRYPT", "<metadata_protection_kind>ENCRYPT",
                           "<data_protection_kind>ENCRYPT", "<topic_expression>*</topic_expression>"}) {
    EXPECT_NE(gov.find(rule), std::string::npos) << rule;
  }
  EXPECT_EQ(sec::parse_governance_kind("per-topic"), sec::GovernanceKind::kPerTopic);
  EXPECT_EQ(sec::parse_governance_kind("encrypt-all"), sec::GovernanceKind::kEncryptAll);
  EXPECT_EQ(sec::to_string(sec::GovernanceKind::kEncryptAll), "encrypt-all");
  try {
    sec::parse_governance_kind("none");
    ADD_FAILURE() << "unknown governance accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("governance 'none': unknown (known: per-topic, encrypt-all)"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(KeystoreTest, PreflightRejectsForgedAndTamperedDocuments) {
  // Work on a copy: the suite's keystore stays good.
  const std::string copy = tmp_->path() + "/forged";
  std::filesystem::copy(dir_, copy, std::filesystem::copy_options::recursive);
  const std::string echo = copy + "/identities/monitor";
  // CVE-2023-24010: the monitor grants itself everything, signed with its identity key.
  std::string xml = testing::slurp(echo + "/permissions.xml");
  const auto end = xml.find("</allow_rule>");
  xml.insert(end, "<publish><topics><topic>*</topic></topics></publish>\n");
  testing::self_sign_permissions(copy, "monitor", xml);
  try {
    sec::preflight_identity(sec::keystore_paths(copy, "monitor"));
    ADD_FAILURE() << "self-signed permissions accepted";
  } catch (const sec::SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find(echo + "/permissions.p7s"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not verify against the permissions CA"), std::string::npos) << e.what();
  }
  // A tampered signed document (one byte of the signed content).
  std::string p7s = testing::slurp(copy + "/governance.p7s");
  const auto pos = p7s.find("ENCRYPT");
  ASSERT_NE(pos, std::string::npos);
  p7s.replace(pos, 7, "NONE   ");
  std::ofstream(copy + "/governance.p7s", std::ios::trunc) << p7s;
  EXPECT_THROW(sec::preflight_keystore(copy), sec::SecurityError);
  // One CA for both roles: refused (the keystore command never makes one).
  const std::string one = tmp_->path() + "/one-ca";
  std::filesystem::copy(dir_, one, std::filesystem::copy_options::recursive);
  std::filesystem::copy_file(one + "/identity_ca.pem", one + "/permissions_ca.pem",
                             std::filesystem::copy_options::overwrite_existing);
  try {
    sec::preflight_keystore(one);
    ADD_FAILURE() << "one CA for identities and permissions accepted";
  } catch (const sec::SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("CVE-2023-24010"), std::string::npos) << e.what();
  }
  // A certificate whose permissions grant another subject.
  const std::string swap = tmp_->path() + "/swap";
  std::filesystem::copy(dir_, swap, std::filesystem::copy_options::recursive);
  std::filesystem::copy_file(swap + "/identities/controller_pt-aftsmc/permissions.p7s",
                             swap + "/identities/monitor/permissions.p7s",
                             std::filesystem::copy_options::overwrite_existing);
  try {
    sec::preflight_identity(sec::keystore_paths(swap, "monitor"));
    ADD_FAILURE() << "another identity's permissions accepted";
  } catch (const sec::SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("grants subject 'CN=controller/pt-aftsmc,O=SkyArm'"), std::string::npos)
        << e.what();
  }
}

TEST(KeystoreCommand, BadArgumentsExit2) {
  testing::TempDir tmp;
  const auto run = [](std::vector<std::string> args) {
    args.insert(args.begin(), {testing::skyarm_tool(), "keystore", "create"});
    return testing::run_command(args);
  };
  auto r = run({tmp.path() + "/a", "--components", "plant,intruder"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("component 'intruder': unknown role"), std::string::npos) << r.output;
  r = run({tmp.path() + "/b", "--components", "plant", "--days", "0"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--days 0"), std::string::npos) << r.output;
  r = run({tmp.path() + "/c", "--components", "controller/a;rm"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = run({});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // An existing keystore is not replaced without --force.
  ASSERT_EQ(run({tmp.path() + "/d", "--components", "plant", "--days", "1"}).exit_code, 0);
  r = run({tmp.path() + "/d", "--components", "plant"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("already holds a keystore"), std::string::npos) << r.output;
  EXPECT_EQ(run({tmp.path() + "/d", "--components", "plant", "--force"}).exit_code, 0);
  // An unknown governance: exit 2 naming it, and no keystore left behind.
  r = run({tmp.path() + "/e", "--components", "plant", "--governance", "plaintext"});
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("governance 'plaintext': unknown"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(tmp.path() + "/e"));
  // --governance encrypt-all writes that document, signed.
  ASSERT_EQ(run({tmp.path() + "/f", "--components", "plant", "--governance", "encrypt-all"}).exit_code, 0);
  EXPECT_EQ(testing::slurp(tmp.path() + "/f/governance.xml"), sec::governance_xml(sec::GovernanceKind::kEncryptAll));
}

}  // namespace
}  // namespace skyarm

namespace skyarm {
namespace {

/// The secured-start counter and the secured benchmark variants refuse bad arguments before
/// they start anything (exit 2, naming the argument).
TEST(SecuredStartScripts, BadArgumentsExit2) {
  const std::string check = std::string(SKYARM_SOURCE_DIR) + "/scripts/secure_start_check.sh";
  const std::string bench = std::string(SKYARM_SOURCE_DIR) + "/bench/loop_latency.sh";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{check, "--runs", "0"}, "--runs must be a positive integer, got '0'"},
      {{check, "--seconds", "x"}, "--seconds must be a positive integer, got 'x'"},
      {{check, "--domains", "5-2"}, "--domains must be FIRST-LAST"},
      {{check, "--domains", "160-240"}, "--domains must be FIRST-LAST"},
      {{check, "--keystore", "/nonexistent/ks"}, "--keystore '/nonexistent/ks': not a directory"},
      {{check, "--launch", "/nonexistent.yaml"}, "--launch '/nonexistent.yaml': no such file"},
      {{check, "--bogus"}, "unknown option '--bogus'"},
      {{bench, "--variants", "secure bogus"}, "unknown variant 'bogus' (default, shm, udp, secure, secure_all, secure_shm)"},
      {{bench, "--report", "../x"}, "--report must be a file name of letters, digits, '_' and '-', got '../x'"},
      {{bench, "--domain-base", "x"}, "--domain-base must be a non-negative integer, got 'x'"},
      {{bench, "--domain-base", "230"}, "--domain-base must be <= 212"},
      {{bench, "--rt", "maybe"}, "--rt takes off and/or on, got 'maybe'"},
  };
  for (const auto& [args, message] : cases) {
    const auto r = testing::run_command(args);
    EXPECT_EQ(r.exit_code, 2) << args[1] << " " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
  }
  const auto r = testing::run_command({"/usr/bin/python3", std::string(SKYARM_SOURCE_DIR) + "/bench/proc_cpu.py",
                                       "--domain", "1", "--out", "/dev/null", "--window", "0"});
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--window must be > 0"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace skyarm
