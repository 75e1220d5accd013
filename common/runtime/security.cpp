#include "common/runtime/security.h"

#include <fastrtps/config.h>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "common/runtime/participant.h"
#include "common/runtime/topics.h"

#if !HAVE_SECURITY
#error "SkyArm needs Fast DDS built with security (HAVE_SECURITY): a build without it ignores the dds.sec.* properties silently"
#endif

namespace skyarm::runtime::security {

namespace fs = std::filesystem;

namespace {

// ---- small OpenSSL RAII helpers ----------------------------------------------------------
struct BioFree { void operator()(BIO* b) const { BIO_free_all(b); } };
struct X509Free { void operator()(X509* x) const { X509_free(x); } };
struct KeyFree { void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); } };
struct StoreFree { void operator()(X509_STORE* s) const { X509_STORE_free(s); } };
struct CtxFree { void operator()(X509_STORE_CTX* c) const { X509_STORE_CTX_free(c); } };
struct P7Free { void operator()(PKCS7* p) const { PKCS7_free(p); } };
using Bio = std::unique_ptr<BIO, BioFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;
using Store = std::unique_ptr<X509_STORE, StoreFree>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, CtxFree>;
using P7 = std::unique_ptr<PKCS7, P7Free>;

/// The oldest OpenSSL error on this thread, as text (and the queue cleared).
std::string ssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "no OpenSSL detail";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

std::string bio_text(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

std::string time_text(const ASN1_TIME* t) {
  Bio b(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(b.get(), t);
  return bio_text(b.get());
}

void require_readable(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw SecurityError(path, what, "missing (is the keystore path right?)");
  if (fs::is_directory(path, ec)) throw SecurityError(path, what, "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in || in.peek() == std::ifstream::traits_type::eof()) {
    throw SecurityError(path, what, in ? "empty file" : "cannot be read (permissions?)");
  }
}

Cert load_cert(const std::string& path, const std::string& what) {
  require_readable(path, what);
  Bio in(BIO_new_file(path.c_str(), "r"));
  if (!in) throw SecurityError(path, what, "cannot be opened: " + ssl_error());
  Cert c(PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr));
  if (!c) throw SecurityError(path, what, "not a PEM X.509 certificate: " + ssl_error());
  return c;
}

std::string subject_of(X509* c) {
  Bio b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(c), 0, XN_FLAG_RFC2253 & ~ASN1_STRFLGS_ESC_MSB);
  return bio_text(b.get());
}

/// The certificate is within its validity period now.
void check_validity(X509* c, const std::string& path, const std::string& what) {
  if (X509_cmp_current_time(X509_get0_notBefore(c)) > 0) {
    throw SecurityError(path, what, "not valid yet (notBefore " + time_text(X509_get0_notBefore(c)) + ")");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(c)) < 0) {
    throw SecurityError(path, what, "expired on " + time_text(X509_get0_notAfter(c)) +
                                        " (create a new keystore: skyarm keystore create)");
  }
}

Store store_of(X509* ca) {
  Store s(X509_STORE_new());
  if (!s || X509_STORE_add_cert(s.get(), ca) != 1) throw std::runtime_error("X509_STORE: " + ssl_error());
  return s;
}

/// Verifies `path` (S/MIME, signed by a certificate chaining to `ca`); returns the content.
std::string verify_smime(const std::string& path, const std::string& what, X509* ca,
                         const std::string& ca_path) {
  require_readable(path, what);
  Bio in(BIO_new_file(path.c_str(), "r"));
  if (!in) throw SecurityError(path, what, "cannot be opened: " + ssl_error());
  BIO* indata_raw = nullptr;
  P7 p7(SMIME_read_PKCS7(in.get(), &indata_raw));
  Bio indata(indata_raw);
  if (!p7) throw SecurityError(path, what, "not an S/MIME signed document: " + ssl_error());
  Store store = store_of(ca);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), indata.get(), out.get(), PKCS7_TEXT) != 1) {
    throw SecurityError(path, what,
                        "signature does not verify against the permissions CA '" + ca_path +
                            "' (signed by another key or CA, or modified: " + ssl_error() + ")");
  }
  return bio_text(out.get());
}

std::string between(const std::string& text, const std::string& open, const std::string& close) {
  const auto a = text.find(open);
  if (a == std::string::npos) return {};
  const auto b = text.find(close, a + open.size());
  if (b == std::string::npos) return {};
  std::string v = text.substr(a + open.size(), b - a - open.size());
  const auto first = v.find_first_not_of(" \t\r\n");
  const auto last = v.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? std::string() : v.substr(first, last - first + 1);
}

std::string file_url(const std::string& path) { return "file://" + path; }

std::string absolute(const std::string& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return ec ? p : a.lexically_normal().string();
}

}  // namespace

std::optional<std::string> select_security_dir(const std::optional<std::string>& flag) {
  if (flag) {
    if (flag->empty()) throw SecurityError("--security", "keystore", "empty path");
    return flag;
  }
  if (const char* env = std::getenv(kSecurityEnv); env && *env) return std::string(env);
  return std::nullopt;
}

std::string identity_file_name(const std::string& name) {
  if (name.empty()) throw std::invalid_argument("security: a secured participant needs a name");
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-' || c == '/';
    if (!ok) {
      throw std::invalid_argument("security: participant name '" + name +
                                  "': only letters, digits and . _ - / may name an identity");
    }
  }
  std::string file = name;
  std::replace(file.begin(), file.end(), '/', '_');
  if (file.front() == '.' || name.find("..") != std::string::npos) {
    throw std::invalid_argument("security: participant name '" + name + "': not a valid identity name");
  }
  return file;
}

std::string subject_name(const std::string& name) { return "CN=" + name + ",O=SkyArm"; }

std::string openssl_subject(const std::string& name) {
  std::string cn;
  for (const char c : name) {
    if (c == '/') cn += '\\';
    cn += c;
  }
  return "/O=SkyArm/CN=" + cn;
}

KeystorePaths keystore_paths(const std::string& dir, const std::string& name) {
  KeystorePaths p;
  p.dir = absolute(dir);
  p.identity = identity_file_name(name);
  p.identity_ca = p.dir + "/identity_ca.pem";
  p.permissions_ca = p.dir + "/permissions_ca.pem";
  p.governance = p.dir + "/governance.p7s";
  const std::string id = p.dir + "/identities/" + p.identity;
  p.certificate = id + "/cert.pem";
  p.private_key = id + "/key.pem";
  p.permissions = id + "/permissions.p7s";
  return p;
}

void preflight_keystore(const std::string& dir_in) {
  const std::string dir = absolute(dir_in);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw SecurityError(dir, "keystore", "not a directory (create one: skyarm keystore create DIR)");
  }
  const std::string id_ca_path = dir + "/identity_ca.pem";
  const std::string perm_ca_path = dir + "/permissions_ca.pem";
  Cert id_ca = load_cert(id_ca_path, "identity CA");
  Cert perm_ca = load_cert(perm_ca_path, "permissions CA");
  check_validity(id_ca.get(), id_ca_path, "identity CA");
  check_validity(perm_ca.get(), perm_ca_path, "permissions CA");
  // CVE-2023-24010: with one CA for both, any identity may sign its own permissions.
  EVP_PKEY* a = X509_get0_pubkey(id_ca.get());
  EVP_PKEY* b = X509_get0_pubkey(perm_ca.get());
  if (X509_cmp(id_ca.get(), perm_ca.get()) == 0 || (a && b && EVP_PKEY_eq(a, b) == 1)) {
    throw SecurityError(perm_ca_path, "permissions CA",
                        "is the identity CA (or has its key): the permissions CA must be a separate "
                        "CA (CVE-2023-24010: any identity could sign its own permissions)");
  }
  verify_smime(dir + "/governance.p7s", "governance", perm_ca.get(), perm_ca_path);
}

void preflight_identity(const KeystorePaths& p) {
  preflight_keystore(p.dir);
  Cert id_ca = load_cert(p.identity_ca, "identity CA");
  Cert perm_ca = load_cert(p.permissions_ca, "permissions CA");
  const std::string ident = "identity '" + p.identity + "' certificate";
  Cert cert = load_cert(p.certificate, ident);
  check_validity(cert.get(), p.certificate, ident);
  {
    Store store = store_of(id_ca.get());
    StoreCtx ctx(X509_STORE_CTX_new());
    if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1) {
      throw std::runtime_error("X509_STORE_CTX: " + ssl_error());
    }
    if (X509_verify_cert(ctx.get()) != 1) {
      const int err = X509_STORE_CTX_get_error(ctx.get());
      ERR_clear_error();
      throw SecurityError(p.certificate, ident,
                          std::string("does not chain to the identity CA '") + p.identity_ca +
                              "': " + X509_verify_cert_error_string(err));
    }
  }
  const std::string key_what = "identity '" + p.identity + "' private key";
  require_readable(p.private_key, key_what);
  {
    Bio in(BIO_new_file(p.private_key.c_str(), "r"));
    if (!in) throw SecurityError(p.private_key, key_what, "cannot be opened: " + ssl_error());
    Key key(PEM_read_bio_PrivateKey(in.get(), nullptr, nullptr, nullptr));
    if (!key) throw SecurityError(p.private_key, key_what, "not an unencrypted PEM private key: " + ssl_error());
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      throw SecurityError(p.private_key, key_what, "does not match the certificate " + p.certificate);
    }
  }
  const std::string perm_what = "identity '" + p.identity + "' permissions";
  const std::string content = verify_smime(p.permissions, perm_what, perm_ca.get(), p.permissions_ca);
  const std::string granted = between(content, "<subject_name>", "</subject_name>");
  const std::string subject = subject_of(cert.get());
  if (granted != subject) {
    throw SecurityError(p.permissions, perm_what,
                        "grants subject '" + granted + "' but the certificate's subject is '" +
                            subject + "'");
  }
}

std::vector<std::pair<std::string, std::string>> security_properties(const KeystorePaths& p) {
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", file_url(p.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", file_url(p.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", file_url(p.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", file_url(p.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", file_url(p.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", file_url(p.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

KeystorePaths secure_participant_qos(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& dir,
                                     const std::string& participant_name) {
  KeystorePaths paths = keystore_paths(dir, participant_name);
  preflight_identity(paths);
  apply_security(qos, paths);
  return paths;
}

void apply_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const KeystorePaths& p) {
  auto& props = qos.properties().properties();
  props.erase(std::remove_if(props.begin(), props.end(),
                             [](const auto& prop) { return prop.name().rfind("dds.sec.", 0) == 0; }),
              props.end());
  for (const auto& [name, value] : security_properties(p)) props.emplace_back(name, value);
}

std::string verify_security_active(const eprosima::fastdds::dds::DomainParticipant& participant,
                                   const KeystorePaths& p) {
  const auto qos = participant.get_qos();
  const auto& props = qos.properties().properties();
  for (const auto& [name, value] : security_properties(p)) {
    const auto it = std::find_if(props.begin(), props.end(),
                                 [&](const auto& prop) { return prop.name() == name; });
    if (it == props.end()) {
      throw DdsError("security NOT active on participant '" + qos.name().to_string() +
                     "': property " + name + " missing from the created participant's QoS; "
                     "refusing to run unsecured");
    }
    if (it->value() != value) {
      throw DdsError("security NOT active as asked on participant '" + qos.name().to_string() +
                     "': property " + name + " = '" + it->value() + "', expected '" + value +
                     "'; refusing to run");
    }
  }
  return "security active: PKI-DH identity " + p.certificate + ", Access-Permissions " +
         p.permissions + ", AES-GCM-GMAC (keystore " + p.dir + ")";
}

// ---- roles ----------------------------------------------------------------------------

namespace {
namespace t = runtime::topic;
const std::vector<std::string> kEverything{"*"};
}  // namespace

RolePermissions role_permissions(const std::string& name) {
  identity_file_name(name);  // validates
  const std::string first = name.substr(0, name.find('/'));
  RolePermissions r;
  if (name == "plant") {
    r = {"plant", {t::kPlantState, t::kPlantTruth, t::kPlantStatus, t::kSimControl, t::kConfig},
         {t::kCommand, t::kSimControl, t::kSwitch, t::kConfig}};  // switch: hot-swap requests
  } else if (name == "reference") {
    r = {"reference", {t::kReference, t::kConfig}, {t::kSimControl}};
  } else if (name == "observer") {
    r = {"observer", {t::kEstimate, t::kObserverStatus, t::kConfig}, {t::kPlantState, t::kSimControl}};
  } else if (first == "controller") {
    // Controllers read the other controllers' status (who is stronger) and switch requests.
    r = {"controller", {t::kCommand, t::kControllerStatus, t::kConfig},
         {t::kPlantState, t::kEstimate, t::kReference, t::kControllerStatus, t::kSimControl,
          t::kSwitch}};
  } else if (first == "logger" || first == "recorder") {
    r = {"logger", {}, kEverything};
  } else if (first == "bridge") {
    // The Foxglove bridge relays every topic and publishes nothing (components/bridge).
    r = {"bridge", {}, kEverything};
  } else if (first == "monitor") {
    r = {"monitor", {t::kMonitorAlarm, t::kConfig}, kEverything};
  } else if (name == "skyarm-switch" || name == "skyarm/switch") {
    r = {"switch tool", {t::kSwitch}, kEverything};
  } else if (first == "skyarm") {  // the tools: skyarm/topic-echo, ...
    r = {"tool", {}, kEverything};
  } else {
    throw std::invalid_argument("component '" + name + "': unknown role (known: " + known_roles() + ")");
  }
  return r;
}

std::string known_roles() {
  return "plant, reference, observer, controller/<id>, logger[/<id>], recorder[/<id>], "
         "monitor[/<id>], bridge[/<id>], skyarm-switch, skyarm/<tool>";
}

std::vector<std::string> default_components() {
  std::vector<std::string> all{"plant", "reference", "observer"};
  for (const auto& c : expand_component("controller")) all.push_back(c);
  all.push_back("logger");
  all.push_back("monitor");
  all.push_back("bridge");
  for (const auto& c : expand_component("tools")) all.push_back(c);
  return all;
}

std::vector<std::string> expand_component(const std::string& c) {
  if (c == "controller") return {"controller/ftsmc", "controller/aftsmc", "controller/pt-aftsmc"};
  if (c == "tools") {
    return {"skyarm/topic-list", "skyarm/topic-echo", "skyarm/topic-hz", "skyarm-switch"};
  }
  return {c};
}

// ---- documents --------------------------------------------------------------------------

namespace {
constexpr const char* kDomains =
    "<domains><id_range><min>0</min><max>232</max></id_range></domains>";

void topics_block(std::ostringstream& o, const char* kind, const std::vector<std::string>& topics) {
  if (topics.empty()) return;
  o << "        <" << kind << ">\n          <topics>\n";
  for (const auto& t : topics) o << "            <topic>" << t << "</topic>\n";
  o << "          </topics>\n        </" << kind << ">\n";
}
}  // namespace

GovernanceKind parse_governance_kind(const std::string& name) {
  if (name == "per-topic") return GovernanceKind::kPerTopic;
  if (name == "encrypt-all") return GovernanceKind::kEncryptAll;
  throw std::invalid_argument("governance '" + name + "': unknown (known: " + governance_kinds() + ")");
}

std::string to_string(GovernanceKind kind) {
  return kind == GovernanceKind::kPerTopic ? "per-topic" : "encrypt-all";
}

std::string governance_kinds() { return "per-topic, encrypt-all"; }

DomainProtection domain_protection(GovernanceKind kind) {
  if (kind == GovernanceKind::kEncryptAll) return {"ENCRYPT", "ENCRYPT", "ENCRYPT"};
  // Discovery and liveliness messages carry topic names, types and QoS (all public in this
  // repository): signed, so nobody without the keys can forge or withdraw an endpoint. No
  // whole-message protection: every submessage that matters is protected on its own.
  return {"SIGN", "SIGN", "NONE"};
}

std::vector<TopicProtection> topic_protections(GovernanceKind kind) {
  if (kind == GovernanceKind::kEncryptAll) {
    return {{"*", "ENCRYPT", "ENCRYPT", "every topic encrypted as submessage and as payload"}};
  }
  // No *_WITH_ORIGIN_AUTHENTICATION: in Fast DDS 2.9.1 some readers of such a topic receive
  // nothing (docs/security.md, "Origin authentication").
  const char* kActed = "SIGN";
  const char* kMission = "ENCRYPT";
  return {
      {t::kCommand, kActed, "NONE",
       "moves the arm: nobody without the keys can forge or alter one; not secret"},
      {t::kSwitch, kActed, "NONE", "changes which controller commands the arm; not secret"},
      {t::kSimControl, kActed, "NONE", "starts and ends the run (SIM_SHUTDOWN); not secret"},
      {t::kControllerStatus, kActed, "NONE", "controllers act on each other's status (ownership); not secret"},
      {t::kPlantState, kMission, "NONE", "drives every command, and says where the vehicle is (mission data)"},
      {t::kEstimate, kMission, "NONE", "drives the command; derived from the state (mission data)"},
      {t::kReference, kMission, "NONE", "drives the command, and is the mission plan: where the arm goes"},
      {t::kPlantTruth, kMission, "NONE", "the true state (mission data); only recorded and monitored"},
      {t::kPlantStatus, kActed, "NONE", "telemetry, only recorded and monitored; not secret"},
      {t::kObserverStatus, kActed, "NONE", "telemetry, only recorded and monitored; not secret"},
      {t::kMonitorAlarm, kActed, "NONE", "alarms, only recorded and shown; not secret"},
      {t::kConfig, kMission, "NONE",
       "each process's scenario, the mission plan (reference) included; a forged one could stop the loop"},
      {"*", kMission, "NONE", "a topic not classified above: encrypted until it is classified"},
  };
}

std::string governance_xml(GovernanceKind kind) {
  const DomainProtection d = domain_protection(kind);
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<!-- SkyArm DDS Security governance '" << to_string(kind) << "' (skyarm keystore create):\n"
       "     every participant authenticated, every topic access-controlled; the protection of\n"
       "     each topic and why: docs/security.md. -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
       "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
       "  <domain_access_rules>\n"
       "    <domain_rule>\n"
       "      " << kDomains << "\n"
       "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>" << d.discovery << "</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>" << d.liveliness << "</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>" << d.rtps << "</rtps_protection_kind>\n"
       "      <topic_access_rules>\n";
  for (const auto& r : topic_protections(kind)) {
    o << "        <!-- " << r.why << " -->\n"
         "        <topic_rule>\n"
         "          <topic_expression>" << r.topic_expression << "</topic_expression>\n"
         "          <enable_discovery_protection>true</enable_discovery_protection>\n"
         "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
         "          <enable_read_access_control>true</enable_read_access_control>\n"
         "          <enable_write_access_control>true</enable_write_access_control>\n"
         "          <metadata_protection_kind>" << r.metadata << "</metadata_protection_kind>\n"
         "          <data_protection_kind>" << r.data << "</data_protection_kind>\n"
         "        </topic_rule>\n";
  }
  o << "      </topic_access_rules>\n"
       "    </domain_rule>\n"
       "  </domain_access_rules>\n"
       "</dds>\n";
  return o.str();
}

std::string permissions_xml(const std::string& name, const std::string& not_before,
                            const std::string& not_after) {
  const RolePermissions r = role_permissions(name);
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<!-- SkyArm DDS Security permissions of '" << name << "' (role " << r.role
    << "), skyarm keystore create. -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
       "     xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
       "  <permissions>\n"
       "    <grant name=\"" << identity_file_name(name) << "\">\n"
       "      <subject_name>" << subject_name(name) << "</subject_name>\n"
       "      <validity>\n"
       "        <not_before>" << not_before << "</not_before>\n"
       "        <not_after>" << not_after << "</not_after>\n"
       "      </validity>\n"
       "      <allow_rule>\n"
       "        " << kDomains << "\n";
  topics_block(o, "publish", r.publish);
  topics_block(o, "subscribe", r.subscribe);
  o << "      </allow_rule>\n"
       "      <default>DENY</default>\n"
       "    </grant>\n"
       "  </permissions>\n"
       "</dds>\n";
  return o.str();
}

}  // namespace skyarm::runtime::security
