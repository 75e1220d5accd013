#pragma once
/// @file
/// DDS Security for every SkyArm participant: one keystore directory, one flag.
///
/// A component runs secured with `--security DIR` (or SKYARM_SECURITY=DIR when the flag is
/// absent). DIR is a keystore made by `skyarm keystore create DIR` (tools/skyarm/
/// keystore_command.cpp); its layout:
///
///     DIR/identity_ca.pem                 identity CA certificate (signs component certificates)
///     DIR/permissions_ca.pem              permissions CA certificate (signs governance and
///                                         permissions; a DIFFERENT CA: CVE-2023-24010)
///     DIR/governance.xml, governance.p7s  the domain rules, and the same signed (S/MIME)
///     DIR/identities/<id>/cert.pem        the component's certificate (identity CA)
///     DIR/identities/<id>/key.pem         its private key (ECDSA P-256, mode 0600)
///     DIR/identities/<id>/permissions.xml, permissions.p7s   its grant, and the same signed
///     DIR/private/*.key.pem               the two CA keys: needed to create, never at run time
///
/// The identity is chosen by the participant name: `<id>` = identity_file_name(name), the name
/// with '/' replaced by '_' ("controller/pt-aftsmc" -> "controller_pt-aftsmc"). A certificate's
/// subject is "CN=<participant name>,O=SkyArm" and its permissions grant names that subject.
///
/// What a secured participant does (Participant's constructor, common/runtime/participant.cpp):
/// 1. preflight_identity(): every file exists and is readable; the certificate is within its
///    validity period and chains to DIR/identity_ca.pem; the key matches the certificate; the
///    governance and permissions documents verify against DIR/permissions_ca.pem (S/MIME), and
///    the two CAs are different certificates. Each failure is a SecurityError naming the file
///    (exit 2): Fast DDS's own answer to these is an opaque create_participant failure, or for
///    a certificate that expires later, nothing at all.
/// 2. apply_security(): sets the dds.sec.* properties (builtin.PKI-DH, builtin.Access-
///    Permissions, builtin.AES-GCM-GMAC) on the participant QoS.
/// 3. verify_security_active(): after create_participant, the participant's own QoS must carry
///    every dds.sec.* property with the value asked for (Fast DDS drops broken security
///    configuration silently, and a build without HAVE_SECURITY ignores the properties: that is
///    a compile error here). A participant creation that FAILS with security requested is
///    reported as a security failure naming the keystore. Either way the process refuses to run.
///
/// The role table (role_permissions()) is the single source of the permissions: which topics a
/// component may publish and subscribe, derived from common/runtime/topics.h and the I/O
/// contracts in components/*/node.h.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "common/config/config_error.h"

namespace skyarm::runtime::security {

/// A keystore problem: names the file, what it is and what is wrong. Exit code 2 (it is a
/// ConfigError: the keystore is configuration).
class SecurityError : public config::ConfigError {
 public:
  SecurityError(std::string file, std::string what_file, std::string problem)
      : config::ConfigError(std::move(file), "security " + std::move(what_file), std::move(problem)) {}
};

/// The environment variable read when --security is absent.
inline constexpr const char* kSecurityEnv = "SKYARM_SECURITY";

/// --security if given (even empty: then an error), else SKYARM_SECURITY if set and non-empty,
/// else nullopt (no security). Throws SecurityError for an empty flag value.
std::optional<std::string> select_security_dir(const std::optional<std::string>& flag);

/// "controller/pt-aftsmc" -> "controller_pt-aftsmc". Throws std::invalid_argument for an empty
/// name or one with characters other than [A-Za-z0-9._/-] (or a ".." path element).
std::string identity_file_name(const std::string& participant_name);

/// The X.509 subject of a component's certificate, in RFC 2253 order: "CN=<name>,O=SkyArm".
std::string subject_name(const std::string& participant_name);
/// The same in openssl's -subj syntax ("/O=SkyArm/CN=<name>", '/' in the name escaped).
std::string openssl_subject(const std::string& participant_name);

/// Every file of one identity in a keystore.
struct KeystorePaths {
  std::string dir;
  std::string identity;        ///< identity_file_name(participant name)
  std::string identity_ca;     ///< DIR/identity_ca.pem
  std::string permissions_ca;  ///< DIR/permissions_ca.pem
  std::string governance;      ///< DIR/governance.p7s (signed)
  std::string certificate;     ///< DIR/identities/<id>/cert.pem
  std::string private_key;     ///< DIR/identities/<id>/key.pem
  std::string permissions;     ///< DIR/identities/<id>/permissions.p7s (signed)
};
KeystorePaths keystore_paths(const std::string& dir, const std::string& participant_name);

/// Checks the files every identity shares (both CAs, governance): readable, both CA
/// certificates valid now, distinct, governance signed by the permissions CA. Throws
/// SecurityError. `--check` runs it.
void preflight_keystore(const std::string& dir);
/// preflight_keystore plus the identity's certificate, key and permissions (see the file
/// comment). Throws SecurityError naming the file and the problem.
void preflight_identity(const KeystorePaths& paths);

/// The dds.sec.* properties for `paths`, in the order they are set.
std::vector<std::pair<std::string, std::string>> security_properties(const KeystorePaths& paths);
/// Adds security_properties(paths) to the QoS (replacing any dds.sec.* already there).
void apply_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const KeystorePaths& paths);
/// What every secured participant does before creation: keystore_paths(dir, participant_name),
/// preflight_identity, apply_security. Returns the paths (for verify_security_active after).
KeystorePaths secure_participant_qos(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& dir,
                                     const std::string& participant_name);
/// Throws DdsError (exit 1) unless `participant`'s QoS carries every property of
/// security_properties(paths) with the same value. Returns a one-line description for the log.
std::string verify_security_active(const eprosima::fastdds::dds::DomainParticipant& participant,
                                   const KeystorePaths& paths);

// ---- Roles: who may publish and subscribe what ------------------------------------------

struct RolePermissions {
  std::string role;                    ///< plant, reference, observer, controller, logger, ...
  std::vector<std::string> publish;    ///< topic names (or "*")
  std::vector<std::string> subscribe;  ///< topic names (or "*": every topic)
};

/// The role of a component by its participant name: its first path element ("controller/x"
/// -> controller), with "recorder" = logger; "skyarm-switch" (the `skyarm switch` tool)
/// publishes switch requests, every "skyarm/..." tool (topic list/echo/hz) only reads. Throws
/// std::invalid_argument naming the name and the known roles.
RolePermissions role_permissions(const std::string& participant_name);

/// Known roles, for messages ("plant, reference, ...").
std::string known_roles();

/// The participant names `skyarm keystore create` makes when --components is not given, and
/// the expansion of the shorthands "controller" (every law) and "tools" (every skyarm tool).
std::vector<std::string> default_components();
std::vector<std::string> expand_component(const std::string& component);

/// Which governance document a keystore carries (`skyarm keystore create --governance`).
/// Both: domains 0..232, no unauthenticated participants, join access control, read and write
/// access control on every topic (the permissions decide who may publish and subscribe what).
enum class GovernanceKind {
  /// The default: protection chosen per topic kind from the threat model (docs/security.md,
  /// "Governance per topic"): each sample is protected ONCE, as an RTPS submessage
  /// (metadata_protection_kind), with origin authentication on everything a component acts
  /// on, encryption on the mission data; no payload or whole-message protection on top.
  kPerTopic,
  /// Every protection kind ENCRYPT (rtps, discovery, liveliness, metadata, data): each sample
  /// is encrypted three times. Kept to measure what that costs (bench/loop_latency.sh).
  kEncryptAll,
};
/// "per-topic" | "encrypt-all". Throws std::invalid_argument naming the known kinds.
GovernanceKind parse_governance_kind(const std::string& name);
std::string to_string(GovernanceKind kind);
/// The known kinds, for messages and --help ("per-topic, encrypt-all").
std::string governance_kinds();

/// How one topic (or topic expression) is protected under a governance kind.
struct TopicProtection {
  std::string topic_expression;  ///< a topic name, or "*" (the last rule: anything else)
  std::string metadata;          ///< metadata_protection_kind (submessage)
  std::string data;              ///< data_protection_kind (payload)
  std::string why;               ///< the threat-model reason, written into the XML
};
/// The topic rules of `kind`, in document order (Fast DDS applies the first that matches).
std::vector<TopicProtection> topic_protections(GovernanceKind kind);
/// The domain-level kinds of `kind`: {discovery, liveliness, rtps}_protection_kind.
struct DomainProtection {
  std::string discovery;
  std::string liveliness;
  std::string rtps;
};
DomainProtection domain_protection(GovernanceKind kind);

/// The governance document of `kind`.
std::string governance_xml(GovernanceKind kind = GovernanceKind::kPerTopic);
/// The permissions document of one component: a grant for subject_name(name), valid from
/// `not_before` to `not_after` (ISO 8601, "2026-01-01T00:00:00"), publish/subscribe as
/// role_permissions(name), default DENY.
std::string permissions_xml(const std::string& participant_name, const std::string& not_before,
                            const std::string& not_after);

}  // namespace skyarm::runtime::security
