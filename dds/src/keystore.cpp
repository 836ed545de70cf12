// Creating a DDS Security keystore (security.hpp, docs/security.md): the CA, one identity per
// role, the governance and the per-role permissions, S/MIME-signed by the CA; and the keystore
// `teleop launch` keeps for a setup.
#include "pki.hpp"

#include <openssl/bn.h>
#include <openssl/pem.h>
#include <openssl/x509v3.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>

namespace teleop::dds {

namespace fs = std::filesystem;
using namespace pki;

namespace {

constexpr const char* kOrganisation = "teleop";

/// Writes `text` to `path` created with `mode` (keys 0600), replacing nothing.
void WriteNewFile(const fs::path& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) {
    throw SecurityError(path.string() + ": cannot create (" + std::strerror(errno) + ")");
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = errno;
      ::close(fd);
      throw SecurityError(path.string() + ": cannot write (" + std::strerror(error) + ")");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    throw SecurityError(path.string() + ": cannot write (" + std::strerror(errno) + ")");
  }
}

std::string KeyPem(EVP_PKEY* key) {
  Bio out(BIO_new(BIO_s_mem()));
  if (!out || PEM_write_bio_PrivateKey(out.get(), key, nullptr, nullptr, 0, nullptr, nullptr) != 1)
    Fail("cannot encode a private key");
  return BioText(out.get());
}

std::string CertPem(X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  if (!out || PEM_write_bio_X509(out.get(), cert) != 1) Fail("cannot encode a certificate");
  return BioText(out.get());
}

Key NewEcKey() {
  Key key(EVP_EC_gen("P-256"));  // prime256v1
  if (!key) Fail("cannot generate an ECDSA P-256 key");
  return key;
}

void AddExtension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (ext == nullptr || X509_add_ext(cert, ext, -1) != 1) {
    X509_EXTENSION_free(ext);
    Fail(std::string("cannot add the certificate extension ") + OBJ_nid2sn(nid));
  }
  X509_EXTENSION_free(ext);
}

/// A certificate for `key` named O=teleop, CN=`common_name`, signed by `issuer_key` (self-signed
/// when `issuer` is null), valid from a minute ago for `days`.
Cert NewCertificate(EVP_PKEY* key, const std::string& common_name, X509* issuer,
                    EVP_PKEY* issuer_key, double days) {
  Cert cert(X509_new());
  if (!cert) Fail("cannot allocate a certificate");
  X509_set_version(cert.get(), 2);
  {
    std::unique_ptr<BIGNUM, decltype(&BN_free)> serial(BN_new(), BN_free);
    if (!serial || BN_rand(serial.get(), 120, BN_RAND_TOP_ANY, BN_RAND_BOTTOM_ANY) != 1 ||
        BN_to_ASN1_INTEGER(serial.get(), X509_get_serialNumber(cert.get())) == nullptr)
      Fail("cannot draw a certificate serial number");
  }
  X509_gmtime_adj(X509_getm_notBefore(cert.get()), -60);
  X509_gmtime_adj(X509_getm_notAfter(cert.get()), static_cast<long>(std::lround(days * 86400.0)));
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>(kOrganisation), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>(common_name.c_str()), -1, -1,
                             0);
  X509_set_issuer_name(cert.get(), issuer ? X509_get_subject_name(issuer) : name);
  if (X509_set_pubkey(cert.get(), key) != 1) Fail("cannot set a certificate's key");
  X509* signer = issuer ? issuer : cert.get();
  AddExtension(cert.get(), signer, NID_subject_key_identifier, "hash");
  if (issuer == nullptr) {
    AddExtension(cert.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    AddExtension(cert.get(), signer, NID_key_usage,
                 "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    AddExtension(cert.get(), signer, NID_authority_key_identifier, "keyid:always");
    AddExtension(cert.get(), signer, NID_basic_constraints, "critical,CA:FALSE");
    AddExtension(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  // ecdsa-with-SHA256: the one signature algorithm Fast DDS's PKI-DH accepts for ECDSA keys.
  if (X509_sign(cert.get(), issuer_key, EVP_sha256()) == 0) Fail("cannot sign a certificate");
  return cert;
}

std::string DomainsXml(const KeystoreOptions& options) {
  if (options.domain < 0)
    return "<domains><id_range><min>0</min><max>232</max></id_range></domains>";
  std::string ids = "<id>" + std::to_string(options.domain) + "</id>";
  if (options.link_domain >= 0) ids += "<id>" + std::to_string(options.link_domain) + "</id>";
  return "<domains>" + ids + "</domains>";
}

std::string TopicPatterns(TopicId id, const std::string& name_space, const std::string& indent) {
  if (!name_space.empty()) return indent + "<topic>" + TopicName(name_space, id) + "</topic>\n";
  // Any namespace: "rt/teleop/<suffix>" and "rt/<anything>/teleop/<suffix>" (fnmatch patterns).
  return indent + "<topic>" + TopicName("", id) + "</topic>\n" + indent + "<topic>rt/*/teleop/" +
         TopicSuffix(id) + "</topic>\n";
}

/// One topic rule: access control on both sides, discovery and liveliness protected, payload
/// ENCRYPT, submessages `metadata` (SIGN or NONE).
std::string TopicRule(const std::string& expression, const char* metadata) {
  return "        <topic_rule>\n"
         "          <topic_expression>" +
         expression +
         "</topic_expression>\n"
         "          <enable_discovery_protection>true</enable_discovery_protection>\n"
         "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
         "          <enable_read_access_control>true</enable_read_access_control>\n"
         "          <enable_write_access_control>true</enable_write_access_control>\n"
         "          <metadata_protection_kind>" +
         metadata +
         "</metadata_protection_kind>\n"
         "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
         "        </topic_rule>\n";
}

std::string GovernanceXml(const KeystoreOptions& options) {
  // Authenticated, encrypted discovery and liveliness; every topic access-controlled on both
  // sides; every payload encrypted (AES-GCM: confidentiality and integrity, the writer's key);
  // no unauthenticated participant. Submessages signed (GMAC) on the reliable command topics,
  // whose HEARTBEAT / GAP / ACKNACK an outsider could otherwise forge to suppress a command; not
  // on the 1 kHz streams (best effort, DATA only): Fast DDS 2.9 derives a session key with
  // OpenSSL 3's slow HMAC set-up for every protected part of every received sample, and a
  // replayed stream sample is rejected by the nodes' own sequence and stamp checks
  // (docs/security.md, "Governance"). The first matching rule applies.
  std::string rules;
  for (TopicId id : {TopicId::kFixtureCommand, TopicId::kTrajectory, TopicId::kSlaveCommand,
                     TopicId::kLinkCommand}) {
    rules += TopicRule(std::string("*teleop/") + TopicSuffix(id), "SIGN");
  }
  rules += TopicRule("*", "NONE");
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170801/"
         "omg_shared_ca_governance.xsd\">\n"
         "  <domain_access_rules>\n"
         "    <domain_rule>\n"
         "      " +
         DomainsXml(options) +
         "\n"
         "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
         "      <enable_join_access_control>true</enable_join_access_control>\n"
         "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
         "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
         "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
         "      <topic_access_rules>\n" +
         rules +
         "      </topic_access_rules>\n"
         "    </domain_rule>\n"
         "  </domain_access_rules>\n"
         "</dds>\n";
}

std::string PermissionsXml(const SecurityRole& role, const std::string& subject,
                           std::time_t not_before, std::time_t not_after,
                           const KeystoreOptions& options) {
  const RoleTopics topics = TopicsOf(role.kind);
  auto block = [&](const char* kind, const std::vector<TopicId>& ids) {
    if (ids.empty()) return std::string();
    std::string text = std::string("        <") + kind + ">\n          <topics>\n";
    for (TopicId id : ids) text += TopicPatterns(id, options.name_space, "            ");
    return text + "          </topics>\n        </" + kind + ">\n";
  };
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170801/"
         "omg_shared_ca_permissions.xsd\">\n"
         "  <permissions>\n"
         "    <grant name=\"" +
         role.Name() +
         "\">\n"
         "      <subject_name>" +
         subject +
         "</subject_name>\n"
         "      <validity>\n"
         "        <not_before>" +
         IsoTime(not_before) +
         "</not_before>\n"
         "        <not_after>" +
         IsoTime(not_after) +
         "</not_after>\n"
         "      </validity>\n"
         "      <allow_rule>\n"
         "        " +
         DomainsXml(options) + "\n" + block("publish", topics.publish) +
         block("subscribe", topics.subscribe) +
         "      </allow_rule>\n"
         "      <default>DENY</default>\n"
         "    </grant>\n"
         "  </permissions>\n"
         "</dds>\n";
}

std::string SignWith(X509* ca, EVP_PKEY* ca_key, const std::string& text) {
  Bio in(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  Pkcs7 p7(PKCS7_sign(ca, ca_key, nullptr, in.get(), flags));
  if (!p7) Fail("cannot S/MIME-sign a document");
  Bio out(BIO_new(BIO_s_mem()));
  if (SMIME_write_PKCS7(out.get(), p7.get(), in.get(), flags) != 1) Fail("cannot write S/MIME");
  return BioText(out.get());
}

void CheckOptions(const KeystoreOptions& o) {
  std::vector<std::string> problems;
  if (!(o.valid_days > 0.0 && o.valid_days <= 36500.0)) {
    problems.push_back("--days: expected a number of days in (0, 36500], found " +
                       std::to_string(o.valid_days));
  }
  if (o.slave_ids.empty())
    problems.push_back("--slaves: expected at least one slave id, found none");
  std::set<int> seen;
  for (int id : o.slave_ids) {
    if (id < 0) problems.push_back("--slaves: expected ids >= 0, found " + std::to_string(id));
    if (!seen.insert(id).second)
      problems.push_back("--slaves: expected distinct ids, found " + std::to_string(id) + " twice");
  }
  if (o.domain < -1 || o.domain > 232) {
    problems.push_back("--domain: expected an integer in [0, 232], found " +
                       std::to_string(o.domain));
  }
  if (o.link_domain != -1 && (o.link_domain < 0 || o.link_domain > 232 || o.domain < 0 ||
                              o.link_domain == o.domain || !o.link)) {
    problems.push_back(
        "--link-domain: expected a domain in [0, 232] other than --domain, with "
        "--domain and --link, found " +
        std::to_string(o.link_domain));
  }
  const std::string ns_problem = CheckNamespace(o.name_space);
  if (!ns_problem.empty()) {
    problems.push_back("--namespace: expected ROS-style tokens joined by '/', found '" +
                       o.name_space + "' (" + ns_problem + ")");
  }
  if (problems.empty()) return;
  std::string message = "teleop keys create:";
  for (const auto& p : problems) message += "\n  " + p;
  throw SecurityError(message);
}

}  // namespace

void CreateKeystore(const std::string& dir, const KeystoreOptions& options) {
  CheckOptions(options);
  if (dir.empty()) throw SecurityError("teleop keys create: expected a directory, found ''");
  const fs::path target = fs::absolute(dir).lexically_normal();
  std::error_code error;
  if (fs::exists(target, error)) {
    if (!options.force) {
      throw SecurityError(target.string() + ": exists; pass --force to replace the keystore in it");
    }
    const bool keystore = fs::exists(target / "ca_cert.pem", error);
    const bool empty = fs::is_directory(target, error) && fs::is_empty(target, error);
    if (!keystore && !empty) {
      throw SecurityError(target.string() +
                          ": exists and is not a keystore (no ca_cert.pem); "
                          "--force replaces only a keystore or an empty directory");
    }
  }
  const fs::path partial = target.string() + ".partial";
  fs::remove_all(partial, error);
  if (!fs::create_directories(partial, error) || error) {
    throw SecurityError(partial.string() + ": cannot create (" + error.message() + ")");
  }
  fs::permissions(partial, fs::perms::owner_all, error);
  try {
    const std::time_t now = std::time(nullptr);
    const std::time_t not_before = now - 60;
    const std::time_t not_after =
        now + static_cast<std::time_t>(std::lround(options.valid_days * 86400.0));

    Key ca_key = NewEcKey();
    Cert ca = NewCertificate(ca_key.get(), "teleop CA", nullptr, ca_key.get(), options.valid_days);
    WriteNewFile(partial / "ca_cert.pem", CertPem(ca.get()), 0644);
    WriteNewFile(partial / "ca_key.pem", KeyPem(ca_key.get()), 0600);
    const std::string governance = GovernanceXml(options);
    WriteNewFile(partial / "governance.xml", governance, 0644);
    WriteNewFile(partial / "governance.p7s", SignWith(ca.get(), ca_key.get(), governance), 0644);

    std::vector<SecurityRole> roles = {{RoleKind::kMaster, 0},
                                       {RoleKind::kProxy, 0},
                                       {RoleKind::kCli, 0},
                                       {RoleKind::kLaunch, 0},
                                       {RoleKind::kMonitor, 0}};
    for (int id : options.slave_ids) roles.push_back({RoleKind::kSlave, id});
    if (options.link) roles.push_back({RoleKind::kLink, 0});
    for (const SecurityRole& role : roles) {
      const fs::path own = partial / role.Name();
      fs::create_directory(own, error);
      if (error) throw SecurityError(own.string() + ": cannot create (" + error.message() + ")");
      fs::permissions(own, fs::perms::owner_all, error);
      Key key = NewEcKey();
      Cert cert =
          NewCertificate(key.get(), role.Name(), ca.get(), ca_key.get(), options.valid_days);
      WriteNewFile(own / "cert.pem", CertPem(cert.get()), 0644);
      WriteNewFile(own / "key.pem", KeyPem(key.get()), 0600);
      const std::string permissions =
          PermissionsXml(role, SubjectRfc2253(cert.get()), not_before, not_after, options);
      WriteNewFile(own / "permissions.xml", permissions, 0644);
      WriteNewFile(own / "permissions.p7s", SignWith(ca.get(), ca_key.get(), permissions), 0644);
    }
  } catch (...) {
    fs::remove_all(partial, error);
    throw;
  }
  if (fs::exists(target, error)) fs::remove_all(target, error);
  fs::rename(partial, target, error);
  if (error) {
    throw SecurityError(target.string() + ": cannot move the new keystore into place (" +
                        error.message() + "); it is in " + partial.string());
  }
}

std::string DefaultKeystoreDir(int domain, const std::string& name_space) {
  fs::path state;
  const char* xdg = std::getenv("XDG_STATE_HOME");
  const char* home = std::getenv("HOME");
  if (xdg != nullptr && xdg[0] == '/') {
    state = xdg;  // The XDG base directory rule: a relative value is ignored.
  } else if (home != nullptr && home[0] != '\0') {
    state = fs::path(home) / ".local" / "state";
  } else {
    throw SecurityError(
        "no place for the default keystore: neither XDG_STATE_HOME nor HOME is "
        "set (give --secure DIR, or --insecure)");
  }
  std::string name = std::to_string(domain);
  if (!name_space.empty()) {
    std::string dotted = name_space;
    for (char& c : dotted) {
      if (c == '/') c = '.';
    }
    name += "-" + dotted;
  }
  return (state / "teleop" / "keys" / name).lexically_normal().string();
}

bool IsKeystore(const std::string& dir) {
  std::error_code error;
  return fs::is_regular_file(fs::path(dir) / "ca_cert.pem", error);
}

std::vector<SecurityRole> KeystoreRoles(const std::string& dir) {
  std::vector<SecurityRole> roles;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    if (!entry.is_directory(error)) continue;
    SecurityRole role;
    const std::string name = entry.path().filename().string();
    if (RoleForParticipant("teleop_" + name, role) && role.Name() == name) roles.push_back(role);
  }
  std::sort(roles.begin(), roles.end(), [](const SecurityRole& a, const SecurityRole& b) {
    return a.kind != b.kind ? a.kind < b.kind : a.slave_id < b.slave_id;
  });
  return roles;
}

PreparedKeystore PrepareKeystore(const std::string& dir, const KeystoreOptions& options) {
  if (options.domain < 0 || options.domain > 232) {
    throw SecurityError("PrepareKeystore: expected a domain in [0, 232], found " +
                        std::to_string(options.domain));
  }
  std::vector<SecurityRole> needed = {{RoleKind::kMaster, 0},
                                      {RoleKind::kProxy, 0},
                                      {RoleKind::kCli, 0},
                                      {RoleKind::kLaunch, 0},
                                      {RoleKind::kMonitor, 0}};
  for (int id : options.slave_ids) needed.push_back({RoleKind::kSlave, id});
  if (options.link) needed.push_back({RoleKind::kLink, 0});
  PreparedKeystore result;
  std::error_code error;
  const bool exists = fs::exists(dir, error);
  if (!exists || (fs::is_directory(dir, error) && fs::is_empty(dir, error))) {
    KeystoreOptions create = options;
    create.force = exists;
    CreateKeystore(dir, create);
    result.action = PreparedKeystore::Action::kCreated;
  } else if (!IsKeystore(dir)) {
    throw SecurityError(fs::path(dir).string() + ": exists and is not a keystore (no " +
                        "ca_cert.pem); move it away, or give another keystore with --secure DIR");
  } else {
    const std::vector<SecurityRole> present = KeystoreRoles(dir);
    auto has = [&](const SecurityRole& r) {
      return std::any_of(present.begin(), present.end(), [&](const SecurityRole& p) {
        return p.kind == r.kind && p.slave_id == r.slave_id;
      });
    };
    std::string missing;
    for (const SecurityRole& role : needed) {
      if (!has(role)) missing += (missing.empty() ? "no " : ", ") + role.Name();
    }
    if (missing.empty() && options.link_domain >= 0) {
      try {
        CheckKeystore(dir, {RoleKind::kMonitor, 0}, options.link_domain);
      } catch (const DomainNotGrantedError&) {
        missing = "domain " + std::to_string(options.link_domain) + " (link.domain) not granted";
      }
    }
    if (!missing.empty()) {
      KeystoreOptions create = options;
      create.force = true;
      for (const SecurityRole& role : present) {
        if (role.kind == RoleKind::kSlave &&
            std::find(create.slave_ids.begin(), create.slave_ids.end(), role.slave_id) ==
                create.slave_ids.end()) {
          create.slave_ids.push_back(role.slave_id);
        }
      }
      std::sort(create.slave_ids.begin(), create.slave_ids.end());
      CreateKeystore(dir, create);
      result.action = PreparedKeystore::Action::kRecreated;
      result.reason = missing;
    }
  }
  for (const SecurityRole& role : needed) {
    CheckKeystore(dir, role, options.domain);
    if (options.link_domain >= 0) CheckKeystore(dir, role, options.link_domain);
  }
  return result;
}

void SignDocument(const std::string& dir, const std::string& text, const std::string& signed_path) {
  const fs::path root = fs::absolute(dir);
  Cert ca = LoadCertificate((root / "ca_cert.pem").string());
  Key ca_key = LoadPrivateKey((root / "ca_key.pem").string());
  const std::string smime = SignWith(ca.get(), ca_key.get(), text);
  std::ofstream out(signed_path, std::ios::binary | std::ios::trunc);
  out << smime;
  if (!out) throw SecurityError(signed_path + ": cannot write");
}

}  // namespace teleop::dds
