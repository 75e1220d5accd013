#pragma once
/// @file
/// Test helpers for DDS Security keystores (tests/unit/security and tests/e2e/security_test):
/// run a command without a shell and capture its output, create a keystore with the real
/// `skyarm keystore create`, and forge the bad identities the tests need with libcrypto:
/// an expired certificate, a certificate signed by a foreign CA, and a permissions document
/// signed with an identity's own key (the CVE-2023-24010 attack).

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace skyarm::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout + stderr
};

/// Runs argv (argv[0] looked up in PATH) and returns its exit code and merged output.
inline CommandResult run_command(const std::vector<std::string>& argv) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  std::vector<std::string> copy = argv;
  std::vector<char*> args;
  for (auto& a : copy) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    throw std::runtime_error("cannot start " + argv[0]);
  }
  CommandResult r;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) {
      r.output.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline std::string skyarm_tool() { return std::string(SKYARM_BINARY_DIR) + "/bin/skyarm"; }

/// `skyarm keystore create dir --components ...`; throws with its output unless it exits 0.
inline void create_keystore(const std::string& dir, const std::string& components, int days = 2) {
  const CommandResult r = run_command({skyarm_tool(), "keystore", "create", dir, "--components",
                                       components, "--days", std::to_string(days)});
  if (r.exit_code != 0) {
    throw std::runtime_error("skyarm keystore create failed (" + std::to_string(r.exit_code) + "):\n" + r.output);
  }
}

namespace detail {
inline EVP_PKEY* read_key(const std::string& path) {
  BIO* b = BIO_new_file(path.c_str(), "r");
  if (!b) throw std::runtime_error("cannot open " + path);
  EVP_PKEY* k = PEM_read_bio_PrivateKey(b, nullptr, nullptr, nullptr);
  BIO_free(b);
  if (!k) throw std::runtime_error("no key in " + path);
  return k;
}
inline X509* read_cert(const std::string& path) {
  BIO* b = BIO_new_file(path.c_str(), "r");
  if (!b) throw std::runtime_error("cannot open " + path);
  X509* c = PEM_read_bio_X509(b, nullptr, nullptr, nullptr);
  BIO_free(b);
  if (!c) throw std::runtime_error("no certificate in " + path);
  return c;
}
}  // namespace detail

/// Rewrites `cert_path` as a certificate for the same key and subject, signed by the CA in
/// (ca_cert, ca_key), valid from now + from_s to now + to_s (negative: in the past).
inline void forge_certificate(const std::string& cert_path, const std::string& key_path,
                              const std::string& ca_cert_path, const std::string& ca_key_path,
                              long from_s, long to_s) {
  X509* old = detail::read_cert(cert_path);
  EVP_PKEY* key = detail::read_key(key_path);
  X509* ca = detail::read_cert(ca_cert_path);
  EVP_PKEY* ca_key = detail::read_key(ca_key_path);
  X509* c = X509_new();
  X509_set_version(c, 2);
  ASN1_INTEGER_set(X509_get_serialNumber(c), 4242);
  X509_set_subject_name(c, X509_get_subject_name(old));
  X509_set_issuer_name(c, X509_get_subject_name(ca));
  X509_gmtime_adj(X509_getm_notBefore(c), from_s);
  X509_gmtime_adj(X509_getm_notAfter(c), to_s);
  X509_set_pubkey(c, key);
  if (X509_sign(c, ca_key, EVP_sha256()) <= 0) throw std::runtime_error("X509_sign failed");
  BIO* out = BIO_new_file(cert_path.c_str(), "w");
  PEM_write_bio_X509(out, c);
  BIO_free(out);
  X509_free(c);
  X509_free(old);
  X509_free(ca);
  EVP_PKEY_free(key);
  EVP_PKEY_free(ca_key);
}

/// S/MIME-signs `xml` into `p7s` with (signer cert, key), as `openssl smime -sign -text`.
inline void smime_sign(const std::string& xml_path, const std::string& p7s_path,
                       const std::string& signer_cert, const std::string& signer_key) {
  const CommandResult r = run_command({"openssl", "smime", "-sign", "-text", "-in", xml_path, "-out",
                                       p7s_path, "-signer", signer_cert, "-inkey", signer_key});
  if (r.exit_code != 0) throw std::runtime_error("openssl smime -sign failed:\n" + r.output);
}

/// `openssl smime -verify` of p7s against ca; true if it verifies.
inline bool smime_verifies(const std::string& p7s, const std::string& ca) {
  return run_command({"openssl", "smime", "-verify", "-text", "-in", p7s, "-CAfile", ca, "-out",
                      "/dev/null"})
             .exit_code == 0;
}

/// Replaces the permissions grant of `identity` in keystore `dir` by `xml` signed with the
/// identity's OWN certificate and key (CVE-2023-24010: accepted by Fast DDS 2.9.1 when the
/// identity CA also signs permissions).
inline void self_sign_permissions(const std::string& dir, const std::string& identity,
                                  const std::string& xml) {
  const std::string id = dir + "/identities/" + identity;
  {
    std::ofstream(id + "/permissions.xml", std::ios::trunc) << xml;
  }
  smime_sign(id + "/permissions.xml", id + "/permissions.p7s", id + "/cert.pem", id + "/key.pem");
}

}  // namespace skyarm::testing
