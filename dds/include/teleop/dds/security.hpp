#pragma once
// DDS Security (OMG DDS-Security 1.1, Fast DDS builtin plugins PKI-DH, Access-Permissions,
// AES-GCM-GMAC) with one identity and one permissions document per role (docs/security.md).
//
// A keystore directory holds:
//   ca_cert.pem, ca_key.pem          the CA (ECDSA P-256) that issues identities and signs the
//                                    documents; ca_key.pem is needed only to create or re-sign
//   governance.xml, governance.p7s   the domain rules, S/MIME-signed by the CA
//   <role>/cert.pem, <role>/key.pem  the role's identity (subject O=teleop, CN=<role>)
//   <role>/permissions.xml, .p7s     what the role may publish and subscribe, S/MIME-signed
// Roles: master, proxy, slave_<id>, cli, launch, monitor, and link (the link emulator, only in
// keystores made for it).
//
// Keys and certificates are made with the OpenSSL library (libssl, already a dependency of Fast
// DDS): no shell, no command line to quote, exact error codes, and the same library checks the
// keystore before a participant is created (Fast DDS refuses bad files without a useful message).

#include <teleop/dds/topics.hpp>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace teleop::dds {

/// A keystore that cannot be created or used; the message names the file.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A role's permissions that do not grant the domain asked for.
class DomainNotGrantedError : public SecurityError {
 public:
  using SecurityError::SecurityError;
};

enum class RoleKind {
  kMaster,  ///< Writes master/state; reads master/force_command.
  kProxy,   ///< Writes master/force_command, proxy/state; reads master, slave, fixture, trajectory.
  kSlave,   ///< Writes slave/state; reads proxy/state, slave/command.
  kCli,     ///< Writes fixture/command, trajectory, slave/command, link/command,
            ///< operator/input; reads link/state only.
  kLaunch,  ///< `teleop launch`: reads every topic, re-publishes fixture/command and trajectory.
  kMonitor,  ///< Reads every topic, writes nothing (echo, status, record).
  /// link_node, the link emulator (docs/link.md): a man in the middle by design, it reads and
  /// writes every topic (the topic relay forwards each between domains A and B). Only in a
  /// keystore made with KeystoreOptions::link.
  kLink,
};

struct SecurityRole {
  RoleKind kind = RoleKind::kMonitor;
  int slave_id = 0;  ///< kSlave only.
  /// "master", "proxy", "slave_3", "cli", "launch", "monitor": the keystore sub-directory and CN.
  std::string Name() const;
};

/// The role of a participant created under `participant_name` (Participant's node names):
/// teleop_master, teleop_proxy, teleop_slave_<id>, teleop_cli, teleop_launch, teleop_echo,
/// teleop_status, teleop_record, teleop_monitor, raw_ping (master), raw_pong (proxy). False for
/// any other name.
bool RoleForParticipant(const std::string& participant_name, SecurityRole& role);

/// The topics a role may write and read (the permissions document is generated from this).
struct RoleTopics {
  std::vector<TopicId> publish;
  std::vector<TopicId> subscribe;
};
RoleTopics TopicsOf(RoleKind kind);

struct KeystoreOptions {
  std::vector<int> slave_ids = {1};  ///< One identity slave_<id> each; ids >= 0, distinct.
  double valid_days = 365.0;  ///< Validity of certificates and permissions, days, (0, 36500].
  /// "" : topics of any namespace (rt/teleop/... and rt/*/teleop/...); else only this one.
  std::string name_space;
  int domain = -1;  ///< -1: every domain 0..232; else only this one.
  /// An identity `link` for the link emulator (RoleKind::kLink: may write every topic).
  bool link = false;
  /// With `domain` >= 0: a second domain granted to every role, the topic relay's domain B
  /// (link.domain); -1: none.
  int link_domain = -1;
  bool force = false;  ///< Replace an existing keystore (never a directory that is not one).
};

/// Creates the keystore `dir` (built in `dir`.partial, then renamed). Throws SecurityError.
void CreateKeystore(const std::string& dir, const KeystoreOptions& options);

/// The keystore `teleop launch` keeps for the setup on `domain` and `name_space`, which the
/// steering and inspection commands use when given neither --secure nor --insecure:
/// $XDG_STATE_HOME/teleop/keys/<domain>-<namespace> ('/' of the namespace written '.'; an empty
/// namespace: .../keys/<domain>); XDG_STATE_HOME unset or relative: ~/.local/state. Throws
/// SecurityError when neither XDG_STATE_HOME nor HOME is set.
std::string DefaultKeystoreDir(int domain, const std::string& name_space);

/// True when `dir` holds a keystore (its ca_cert.pem).
bool IsKeystore(const std::string& dir);

/// The roles whose sub-directory keystore `dir` has (master, proxy, slave_<id>, ...).
std::vector<SecurityRole> KeystoreRoles(const std::string& dir);

/// What PrepareKeystore found and did.
struct PreparedKeystore {
  enum class Action { kKept, kCreated, kRecreated } action = Action::kKept;
  std::string reason;  ///< kRecreated: the roles that were missing ("no slave_3").
};

/// `teleop launch`'s keystore for a setup: creates `dir` with `options` when it is missing or
/// empty; re-creates it (a new CA; the slave identities it had plus options.slave_ids) when it is
/// a keystore that lacks one of the roles master, proxy, cli, launch, monitor, slave_<id> of
/// options.slave_ids (and link with options.link), or does not grant options.link_domain; then
/// checks each of these roles with CheckKeystore on options.domain (required in [0, 232]) and
/// options.link_domain. A keystore that fails the check (tampered, expired, foreign files) is
/// reported, never replaced. Throws SecurityError naming the file.
PreparedKeystore PrepareKeystore(const std::string& dir, const KeystoreOptions& options);

/// Absolute paths of what a participant of `role` loads from keystore `dir`.
struct RoleFiles {
  std::string ca_certificate;
  std::string certificate;
  std::string private_key;
  std::string governance;
  std::string permissions;
};
RoleFiles KeystoreFiles(const std::string& dir, const SecurityRole& role);

/// What Fast DDS would refuse, found before it is asked: every file present and readable, the
/// CA and the identity certificate valid now and the identity issued by the CA, the key that of
/// the certificate, governance and permissions signed by the CA (a tampered document fails), a
/// grant for the certificate's subject valid now and covering `domain`. Throws SecurityError
/// naming the file and what to do.
void CheckKeystore(const std::string& dir, const SecurityRole& role, int domain);

/// The participant PropertyPolicy of `role` (name, value): plugins and file:/// URIs.
std::vector<std::pair<std::string, std::string>> SecurityProperties(const std::string& dir,
                                                                    const SecurityRole& role);

/// S/MIME-signs `text` with the keystore's CA (as `openssl smime -sign -text`) into
/// `signed_path`: how the keystore signs its documents, public so a deployment can re-sign an
/// edited document. Throws SecurityError.
void SignDocument(const std::string& dir, const std::string& text, const std::string& signed_path);

}  // namespace teleop::dds
