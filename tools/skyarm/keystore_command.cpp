/// @file
/// `skyarm keystore create DIR [--components a,b,...] [--days N] [--governance KIND] [--force]`: the DDS Security
/// keystore every secured component reads (--security DIR; layout in
/// common/runtime/security.h, roles in security::role_permissions).
///
/// It runs the openssl command (posix_spawnp, arguments as a vector: no shell, nothing a
/// component name could inject) to make:
///   - an identity CA and a SEPARATE permissions CA (ECDSA P-256, self-signed, N days). One CA
///     for both is exploitable in Fast DDS 2.9.1 (CVE-2023-24010: any identity could sign its
///     own permissions);
///   - per component: a P-256 key (0600) and a certificate "CN=<name>,O=SkyArm" signed by the
///     identity CA; its permissions.xml (the role's publish/subscribe rules, default DENY),
///     signed as S/MIME by the permissions CA only;
///   - governance.xml, signed by the permissions CA: --governance per-topic (default: each
///     topic protected once, as a submessage, as its threat model needs) or encrypt-all (every
///     protection kind ENCRYPT: kept for measuring its cost). security::governance_xml;
///     the choice per topic: docs/security.md.
/// The CA keys land in DIR/private/ (0700): they are needed to add identities, never at run
/// time; move them off the deployment hosts. Finally every identity is checked the way a
/// component checks it at start (security::preflight_identity).
///
/// --components takes participant names (controller/<id> for each controller identity); the
/// shorthands "controller" (controller/ftsmc, controller/aftsmc, controller/pt-aftsmc) and
/// "tools" (skyarm/topic-list, -echo, -hz, skyarm-switch) expand. Default: all of them plus
/// plant, reference, observer, logger, monitor.
///
/// Exit codes: 0 created; 2 bad arguments (unknown role, bad name, days out of range, DIR
/// already holds a keystore without --force); 1 openssl failed (its output is shown).

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/runtime/security.h"
#include "tools/skyarm/commands.h"

extern char** environ;

namespace skyarm::tools {
namespace {

namespace fs = std::filesystem;
namespace sec = runtime::security;

/// Runs openssl with `args` (no shell); throws std::runtime_error with its output on failure.
void openssl(const std::vector<std::string>& args) {
  int pipefd[2];
  if (::pipe2(pipefd, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, pipefd[1], 1);
  posix_spawn_file_actions_adddup2(&fa, pipefd[1], 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> full{"openssl"};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, "openssl", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(pipefd[1]);
  if (rc != 0) {
    ::close(pipefd[0]);
    throw std::runtime_error(std::string("cannot run openssl (is it installed?): ") + std::strerror(rc));
  }
  std::string output;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(pipefd[0], buf, sizeof buf);
    if (n > 0) {
      output.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(pipefd[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string cmd = "openssl";
    for (const auto& a : args) cmd += " " + a;
    throw std::runtime_error("'" + cmd + "' failed:\n" + output);
  }
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

void private_mode(const std::string& path) {
  if (::chmod(path.c_str(), 0600) != 0) throw std::runtime_error("chmod " + path + ": " + std::strerror(errno));
}

void new_key(const std::string& path) {
  openssl({"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out", path});
  private_mode(path);
}

std::string iso_utc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

/// The extensions the certificates carry (a config file of our own: the system openssl.cnf
/// would add its v3_ca defaults).
constexpr const char* kOpensslConfig =
    "[req]\n"
    "distinguished_name = dn\n"
    "[dn]\n"
    "[ca_ext]\n"
    "basicConstraints = critical,CA:TRUE\n"
    "keyUsage = critical,keyCertSign,cRLSign,digitalSignature\n"
    "subjectKeyIdentifier = hash\n"
    "[identity_ext]\n"
    "basicConstraints = critical,CA:FALSE\n"
    "keyUsage = critical,digitalSignature,keyAgreement\n"
    "subjectKeyIdentifier = hash\n"
    "authorityKeyIdentifier = keyid\n";

struct CreateOptions {
  std::string dir;
  std::vector<std::string> components;
  int days = 365;
  std::string governance = "per-topic";
  bool force = false;
};

std::vector<std::string> resolve_components(const std::vector<std::string>& given) {
  std::vector<std::string> names;
  std::set<std::string> files;
  for (const auto& g : given.empty() ? sec::default_components() : given) {
    for (const auto& c : sec::expand_component(g)) {
      sec::role_permissions(c);  // throws std::invalid_argument for an unknown role or bad name
      if (!files.insert(sec::identity_file_name(c)).second) {
        if (std::find(names.begin(), names.end(), c) != names.end()) continue;  // repeated
        throw std::invalid_argument("component '" + c + "': its identity file name '" +
                                    sec::identity_file_name(c) + "' clashes with another component");
      }
      names.push_back(c);
    }
  }
  return names;
}

int create(const CreateOptions& o) {
  if (o.days < 1 || o.days > 36500) {
    throw std::invalid_argument("--days " + std::to_string(o.days) + ": must be in [1, 36500]");
  }
  if (o.dir.empty()) throw std::invalid_argument("keystore directory: empty path");
  const std::vector<std::string> components = resolve_components(o.components);
  const sec::GovernanceKind governance = sec::parse_governance_kind(o.governance);  // before any file
  const fs::path dir = fs::absolute(o.dir).lexically_normal();
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw std::invalid_argument("keystore directory '" + dir.string() + "': exists and is not a directory");
  }
  if (fs::exists(dir / "identity_ca.pem", ec) && !o.force) {
    throw std::invalid_argument("keystore directory '" + dir.string() +
                                "' already holds a keystore (identity_ca.pem); --force replaces it");
  }
  fs::create_directories(dir / "private");
  fs::create_directories(dir / "identities");
  fs::permissions(dir / "private", fs::perms::owner_all, fs::perm_options::replace);

  const std::string d = dir.string();
  const std::string cnf = d + "/private/openssl.cnf";
  write_file(cnf, kOpensslConfig);
  const std::string days = std::to_string(o.days);
  const std::string id_ca = d + "/identity_ca.pem", id_ca_key = d + "/private/identity_ca.key.pem";
  const std::string perm_ca = d + "/permissions_ca.pem", perm_ca_key = d + "/private/permissions_ca.key.pem";

  // Two distinct CAs (CVE-2023-24010).
  new_key(id_ca_key);
  openssl({"req", "-config", cnf, "-new", "-x509", "-sha256", "-key", id_ca_key, "-days", days,
           "-subj", "/O=SkyArm/CN=SkyArm Identity CA", "-extensions", "ca_ext", "-out", id_ca});
  new_key(perm_ca_key);
  openssl({"req", "-config", cnf, "-new", "-x509", "-sha256", "-key", perm_ca_key, "-days", days,
           "-subj", "/O=SkyArm/CN=SkyArm Permissions CA", "-extensions", "ca_ext", "-out", perm_ca});

  auto sign = [&](const std::string& xml, const std::string& p7s) {
    openssl({"smime", "-sign", "-text", "-in", xml, "-out", p7s, "-signer", perm_ca, "-inkey", perm_ca_key});
  };
  write_file(d + "/governance.xml", sec::governance_xml(governance));
  sign(d + "/governance.xml", d + "/governance.p7s");

  const std::time_t now = std::time(nullptr);
  // Permissions validity: an hour of slack before (clock skew between hosts), the
  // certificates' period after.
  const std::string not_before = iso_utc(now - 3600);
  const std::string not_after = iso_utc(now + static_cast<std::time_t>(o.days) * 86400);
  for (const auto& c : components) {
    const std::string id_dir = d + "/identities/" + sec::identity_file_name(c);
    fs::create_directories(id_dir);
    new_key(id_dir + "/key.pem");
    openssl({"req", "-config", cnf, "-new", "-x509", "-sha256", "-key", id_dir + "/key.pem",
             "-CA", id_ca, "-CAkey", id_ca_key, "-days", days, "-subj", sec::openssl_subject(c),
             "-extensions", "identity_ext", "-out", id_dir + "/cert.pem"});
    write_file(id_dir + "/permissions.xml", sec::permissions_xml(c, not_before, not_after));
    sign(id_dir + "/permissions.xml", id_dir + "/permissions.p7s");
  }
  // Every identity as a component will check it at start.
  for (const auto& c : components) sec::preflight_identity(sec::keystore_paths(d, c));

  std::cout << "keystore " << d << ": identity CA, separate permissions CA, governance "
            << sec::to_string(governance) << ", "
            << components.size() << " identities valid " << o.days << " days\n";
  for (const auto& c : components) {
    const auto r = sec::role_permissions(c);
    std::cout << "  " << sec::identity_file_name(c) << "  " << sec::subject_name(c) << "  role "
              << r.role << "\n";
  }
  std::cout << "CA keys in " << d << "/private: not needed at run time, keep them off the hosts\n"
            << "run a component secured with --security " << d << " (or SKYARM_SECURITY=" << d << ")\n";
  return 0;
}

}  // namespace

void register_keystore_commands(CLI::App& app, int* exit_code) {
  auto* keystore = app.add_subcommand("keystore", "DDS Security keystores (identity and permissions CAs, "
                                                  "certificates, signed governance and permissions)");
  keystore->require_subcommand(1);
  auto options = std::make_shared<CreateOptions>();
  auto* create_cmd = keystore->add_subcommand(
      "create", "create a keystore: two CAs, one identity and permissions file per component");
  create_cmd->add_option("dir", options->dir, "keystore directory (created)")->required();
  create_cmd->add_option("--components", options->components,
                         "participant names, comma-separated (controller/<id> per controller; "
                         "'controller' and 'tools' expand); default: every component and tool")
      ->delimiter(',');
  create_cmd->add_option("--days", options->days, "validity of the CAs and certificates, days")
      ->capture_default_str();
  create_cmd->add_option("--governance", options->governance,
                         "protection of each topic: per-topic (each topic protected once, as its threat "
                         "model needs: docs/security.md) or encrypt-all (every protection kind ENCRYPT)")
      ->capture_default_str();
  create_cmd->add_flag("--force", options->force, "replace a keystore already in DIR");
  create_cmd->callback([options, exit_code]() { *exit_code = create(*options); });
}

}  // namespace skyarm::tools
