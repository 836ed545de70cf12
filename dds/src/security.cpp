// Checking a DDS Security keystore before a participant uses it, the roles and what each may
// publish and subscribe, and the participant's security properties (security.hpp,
// docs/security.md). Creating a keystore: keystore.cpp.
#include "pki.hpp"

#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <sstream>

namespace teleop::dds {

namespace fs = std::filesystem;
using namespace pki;

namespace {

constexpr int kAllTopics[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
static_assert(static_cast<int>(TopicId::kOperatorInput) == 9,
              "kAllTopics lists every TopicId: update it with the enum");

std::string Asn1Time(const ASN1_TIME* time) {
  Bio out(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(out.get(), time);
  return BioText(out.get());
}

/// Throws unless `cert` is valid now.
void CheckDates(X509* cert, const std::string& path) {
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) > 0) {
    throw SecurityError(path + ": certificate not valid before " +
                        Asn1Time(X509_get0_notBefore(cert)) + " (check the clock)");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) < 0) {
    throw SecurityError(path + ": certificate expired on " + Asn1Time(X509_get0_notAfter(cert)) +
                        "; create a new keystore (`teleop keys create DIR --force`)");
  }
}

/// Verifies the S/MIME document `path` as Fast DDS does (PKCS7_verify against the CA, text
/// mode) and returns its content.
std::string VerifySigned(const std::string& path, X509* ca) {
  const std::string smime = ReadFile(path);
  Bio in(BIO_new_mem_buf(smime.data(), static_cast<int>(smime.size())));
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content_raw));
  Bio content(content_raw);
  if (!p7) throw SecurityError(path + ": not an S/MIME signed document (" + OpenSslError() + ")");
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) Fail("cannot build a certificate store");
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    throw SecurityError(path +
                        ": signature does not verify against the keystore's CA (the "
                        "document was changed after signing, or signed by another CA; re-sign "
                        "it or create a new keystore) (" +
                        OpenSslError() + ")");
  }
  return BioText(out.get());
}

/// Parses "YYYY-MM-DDTHH:MM:SS" (UTC, optional trailing Z); false when malformed.
bool ParseIsoTime(const std::string& text, std::time_t& t) {
  std::tm tm{};
  std::istringstream in(text);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%S");
  if (in.fail()) return false;
  std::string rest;
  in >> rest;
  if (!rest.empty() && rest != "Z") return false;
  t = timegm(&tm);
  return true;
}

/// The text between the first <tag> and </tag> at or after `from`; "" and npos when absent.
std::string Element(const std::string& xml, const std::string& tag, std::size_t from = 0,
                    std::size_t* end = nullptr) {
  const std::string open = "<" + tag + ">";
  const std::string close = "</" + tag + ">";
  const std::size_t begin = xml.find(open, from);
  if (begin == std::string::npos) {
    if (end) *end = std::string::npos;
    return "";
  }
  const std::size_t stop = xml.find(close, begin);
  if (stop == std::string::npos) {
    if (end) *end = std::string::npos;
    return "";
  }
  if (end) *end = stop + close.size();
  return xml.substr(begin + open.size(), stop - begin - open.size());
}

}  // namespace

std::string SecurityRole::Name() const {
  switch (kind) {
    case RoleKind::kMaster:
      return "master";
    case RoleKind::kProxy:
      return "proxy";
    case RoleKind::kSlave:
      return "slave_" + std::to_string(slave_id);
    case RoleKind::kCli:
      return "cli";
    case RoleKind::kLaunch:
      return "launch";
    case RoleKind::kMonitor:
      return "monitor";
    case RoleKind::kLink:
      return "link";
  }
  return "?";
}

bool RoleForParticipant(const std::string& name, SecurityRole& role) {
  static const std::pair<const char*, RoleKind> kTable[] = {
      {"teleop_master", RoleKind::kMaster},
      {"teleop_proxy", RoleKind::kProxy},
      {"teleop_cli", RoleKind::kCli},
      {"teleop_launch", RoleKind::kLaunch},
      {"teleop_echo", RoleKind::kMonitor},
      {"teleop_status", RoleKind::kMonitor},
      {"teleop_record", RoleKind::kMonitor},
      {"teleop_monitor", RoleKind::kMonitor},
      {"teleop_link", RoleKind::kLink},
      {"teleop_link_a", RoleKind::kLink},
      {"teleop_link_b", RoleKind::kLink},
      {"raw_ping", RoleKind::kMaster},  // bench/raw_pingpong: ping writes master/state,
      {"raw_pong", RoleKind::kProxy},   // pong answers with master/force_command.
  };
  for (const auto& [node, kind] : kTable) {
    if (name == node) {
      role = SecurityRole{kind, 0};
      return true;
    }
  }
  const std::string slave_prefix = "teleop_slave_";
  if (name.compare(0, slave_prefix.size(), slave_prefix) == 0 &&
      name.size() > slave_prefix.size() && name.size() <= slave_prefix.size() + 9) {
    int id = 0;
    for (std::size_t i = slave_prefix.size(); i < name.size(); ++i) {
      if (name[i] < '0' || name[i] > '9') return false;
      id = id * 10 + (name[i] - '0');
    }
    role = SecurityRole{RoleKind::kSlave, id};
    return true;
  }
  return false;
}

RoleTopics TopicsOf(RoleKind kind) {
  using T = TopicId;
  std::vector<TopicId> all;
  for (int i : kAllTopics) all.push_back(static_cast<TopicId>(i));
  switch (kind) {
    case RoleKind::kMaster:
      return {{T::kMasterState}, {T::kForceCommand, T::kOperatorInput}};
    case RoleKind::kProxy:
      return {{T::kForceCommand, T::kProxyState},
              {T::kMasterState, T::kSlaveState, T::kFixtureCommand, T::kTrajectory}};
    case RoleKind::kSlave:
      return {{T::kSlaveState}, {T::kProxyState, T::kSlaveCommand}};
    case RoleKind::kCli:
      return {{T::kFixtureCommand, T::kTrajectory, T::kSlaveCommand, T::kLinkCommand,
               T::kOperatorInput},
              {T::kLinkState}};  // `teleop link` waits for the state that confirms a command.
    case RoleKind::kLaunch:
      return {{T::kFixtureCommand, T::kTrajectory}, all};
    case RoleKind::kMonitor:
      return {{}, all};
    case RoleKind::kLink:
      return {all, all};
  }
  return {};
}

RoleFiles KeystoreFiles(const std::string& dir, const SecurityRole& role) {
  const fs::path root = fs::absolute(dir).lexically_normal();
  const fs::path own = root / role.Name();
  return {(root / "ca_cert.pem").string(), (own / "cert.pem").string(), (own / "key.pem").string(),
          (root / "governance.p7s").string(), (own / "permissions.p7s").string()};
}

void CheckKeystore(const std::string& dir, const SecurityRole& role, int domain) {
  const RoleFiles files = KeystoreFiles(dir, role);
  Cert ca = LoadCertificate(files.ca_certificate);
  CheckDates(ca.get(), files.ca_certificate);
  Cert cert = LoadCertificate(files.certificate);
  CheckDates(cert.get(), files.certificate);
  {
    Store store(X509_STORE_new());
    StoreCtx ctx(X509_STORE_CTX_new());
    if (!store || !ctx || X509_STORE_add_cert(store.get(), ca.get()) != 1 ||
        X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1)
      Fail("cannot build a certificate store");
    if (X509_verify_cert(ctx.get()) != 1) {
      throw SecurityError(files.certificate + ": not issued by the keystore's CA " +
                          files.ca_certificate + " (" +
                          X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())) + ")");
    }
  }
  Key key = LoadPrivateKey(files.private_key);
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    throw SecurityError(files.private_key + ": not the key of " + files.certificate);
  }
  VerifySigned(files.governance, ca.get());
  const std::string permissions = VerifySigned(files.permissions, ca.get());

  const std::string subject = SubjectRfc2253(cert.get());
  std::size_t at = 0;
  std::string grant;
  for (;;) {
    std::size_t end = 0;
    const std::size_t begin = permissions.find("<grant", at);
    if (begin == std::string::npos) break;
    end = permissions.find("</grant>", begin);
    if (end == std::string::npos) break;
    const std::string candidate = permissions.substr(begin, end - begin);
    if (Element(candidate, "subject_name") == subject) {
      grant = candidate;
      break;
    }
    at = end;
  }
  if (grant.empty()) {
    throw SecurityError(files.permissions + ": no grant for subject '" + subject + "' of " +
                        files.certificate);
  }
  std::time_t not_before = 0;
  std::time_t not_after = 0;
  const std::string validity = Element(grant, "validity");
  if (!ParseIsoTime(Element(validity, "not_before"), not_before) ||
      !ParseIsoTime(Element(validity, "not_after"), not_after)) {
    throw SecurityError(files.permissions +
                        ": validity: expected not_before and not_after as "
                        "YYYY-MM-DDTHH:MM:SS, found '" +
                        validity + "'");
  }
  const std::time_t now = std::time(nullptr);
  if (now < not_before) {
    throw SecurityError(files.permissions + ": permissions not valid before " +
                        IsoTime(not_before) + " UTC (check the clock)");
  }
  if (now > not_after) {
    throw SecurityError(files.permissions + ": permissions expired on " + IsoTime(not_after) +
                        " UTC; create a new keystore (`teleop keys create DIR --force`)");
  }
  const std::string domains = Element(grant, "domains");
  bool covered = false;
  // Every <id> and every <id_range> of the grant.
  for (std::size_t at = 0; !covered;) {
    std::size_t end = 0;
    const std::string id = Element(domains, "id", at, &end);
    if (end == std::string::npos) break;
    covered = id == std::to_string(domain);
    at = end;
  }
  for (std::size_t at = 0; !covered;) {
    std::size_t end = 0;
    const std::string range = Element(domains, "id_range", at, &end);
    if (end == std::string::npos) break;
    const std::string min = Element(range, "min");
    const std::string max = Element(range, "max");
    covered = !min.empty() && !max.empty() && std::atoi(min.c_str()) <= domain &&
              domain <= std::atoi(max.c_str());
    at = end;
  }
  if (!covered) {
    throw DomainNotGrantedError(files.permissions + ": the grant does not cover domain " +
                                std::to_string(domain) + " (domains " + domains + ")");
  }
}

std::vector<std::pair<std::string, std::string>> SecurityProperties(const std::string& dir,
                                                                    const SecurityRole& role) {
  const RoleFiles f = KeystoreFiles(dir, role);
  auto uri = [](const std::string& path) { return "file://" + path; };  // path is absolute
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {auth + "identity_ca", uri(f.ca_certificate)},
      {auth + "identity_certificate", uri(f.certificate)},
      {auth + "private_key", uri(f.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {access + "permissions_ca", uri(f.ca_certificate)},
      {access + "governance", uri(f.governance)},
      {access + "permissions", uri(f.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace teleop::dds
