#include <teleop/dds/security.hpp>

#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <openssl/x509v3.h>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <set>
#include <sstream>

namespace teleop::dds {

namespace fs = std::filesystem;

namespace {

constexpr const char* kOrganisation = "teleop";
constexpr int kAllTopics[] = {0, 1, 2, 3, 4, 5, 6};

// RAII for the OpenSSL objects used here.
struct BioFree { void operator()(BIO* p) const { BIO_free_all(p); } };
struct KeyFree { void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); } };
struct X509Free { void operator()(X509* p) const { X509_free(p); } };
struct StoreFree { void operator()(X509_STORE* p) const { X509_STORE_free(p); } };
struct StoreCtxFree { void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); } };
struct Pkcs7Free { void operator()(PKCS7* p) const { PKCS7_free(p); } };
struct NameFree { void operator()(X509_NAME* p) const { X509_NAME_free(p); } };
using Bio = std::unique_ptr<BIO, BioFree>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Store = std::unique_ptr<X509_STORE, StoreFree>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, StoreCtxFree>;
using Pkcs7 = std::unique_ptr<PKCS7, Pkcs7Free>;

/// The last OpenSSL error as text (and the queue cleared).
std::string OpenSslError() {
  std::string text;
  unsigned long code = 0;
  while ((code = ERR_get_error()) != 0) {
    char buffer[256];
    ERR_error_string_n(code, buffer, sizeof buffer);
    if (!text.empty()) text += "; ";
    text += buffer;
  }
  return text.empty() ? "no OpenSSL detail" : text;
}

[[noreturn]] void Fail(const std::string& what) {
  throw SecurityError(what + " (" + OpenSslError() + ")");
}

std::string BioText(BIO* bio) {
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(bio, &mem);
  return mem == nullptr ? std::string() : std::string(mem->data, mem->length);
}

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

std::string ReadFile(const std::string& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) {
    throw SecurityError(path + ": missing (create the keystore with `teleop keys create DIR`, "
                        "or give the right DIR to --secure / dds.security_dir)");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) throw SecurityError(path + ": cannot read");
  return text.str();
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
                             reinterpret_cast<const unsigned char*>(common_name.c_str()), -1, -1, 0);
  X509_set_issuer_name(cert.get(), issuer ? X509_get_subject_name(issuer) : name);
  if (X509_set_pubkey(cert.get(), key) != 1) Fail("cannot set a certificate's key");
  X509* signer = issuer ? issuer : cert.get();
  AddExtension(cert.get(), signer, NID_subject_key_identifier, "hash");
  if (issuer == nullptr) {
    AddExtension(cert.get(), signer, NID_basic_constraints, "critical,CA:TRUE");
    AddExtension(cert.get(), signer, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    AddExtension(cert.get(), signer, NID_authority_key_identifier, "keyid:always");
    AddExtension(cert.get(), signer, NID_basic_constraints, "critical,CA:FALSE");
    AddExtension(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  // ecdsa-with-SHA256: the one signature algorithm Fast DDS's PKI-DH accepts for ECDSA keys.
  if (X509_sign(cert.get(), issuer_key, EVP_sha256()) == 0) Fail("cannot sign a certificate");
  return cert;
}

/// The subject exactly as `openssl x509 -noout -subject -nameopt RFC2253` prints it (Fast DDS
/// compares the permissions' subject_name with this text).
std::string SubjectRfc2253(X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  if (!out || X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253) < 0)
    Fail("cannot print a certificate subject");
  return BioText(out.get());
}

Cert LoadCertificate(const std::string& path) {
  const std::string pem = ReadFile(path);
  Bio in(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  Cert cert(PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr));
  if (!cert) throw SecurityError(path + ": not a PEM certificate (" + OpenSslError() + ")");
  return cert;
}

Key LoadPrivateKey(const std::string& path) {
  const std::string pem = ReadFile(path);
  Bio in(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
  Key key(PEM_read_bio_PrivateKey(in.get(), nullptr, nullptr, nullptr));
  if (!key) throw SecurityError(path + ": not a PEM private key (" + OpenSslError() + ")");
  return key;
}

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
    throw SecurityError(path + ": signature does not verify against the keystore's CA (the "
                        "document was changed after signing, or signed by another CA; re-sign "
                        "it or create a new keystore) (" + OpenSslError() + ")");
  }
  return BioText(out.get());
}

std::string IsoTime(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &tm);
  return buffer;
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

std::string DomainsXml(int domain) {
  if (domain >= 0) return "<domains><id>" + std::to_string(domain) + "</id></domains>";
  return "<domains><id_range><min>0</min><max>232</max></id_range></domains>";
}

std::string TopicPatterns(TopicId id, const std::string& name_space, const std::string& indent) {
  if (!name_space.empty()) return indent + "<topic>" + TopicName(name_space, id) + "</topic>\n";
  // Any namespace: "rt/teleop/<suffix>" and "rt/<anything>/teleop/<suffix>" (fnmatch patterns).
  return indent + "<topic>" + TopicName("", id) + "</topic>\n" + indent + "<topic>rt/*/teleop/" +
         TopicSuffix(id) + "</topic>\n";
}

std::string GovernanceXml(int domain) {
  // Authenticated, encrypted discovery and liveliness; every topic access-controlled on both
  // sides; payloads encrypted (AES-GCM: confidentiality and integrity) and submessages signed
  // (GMAC: the sender is a known writer); no unauthenticated participant.
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170801/"
         "omg_shared_ca_governance.xsd\">\n"
         "  <domain_access_rules>\n"
         "    <domain_rule>\n"
         "      " + DomainsXml(domain) + "\n"
         "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
         "      <enable_join_access_control>true</enable_join_access_control>\n"
         "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
         "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
         "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
         "      <topic_access_rules>\n"
         "        <topic_rule>\n"
         "          <topic_expression>*</topic_expression>\n"
         "          <enable_discovery_protection>true</enable_discovery_protection>\n"
         "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
         "          <enable_read_access_control>true</enable_read_access_control>\n"
         "          <enable_write_access_control>true</enable_write_access_control>\n"
         "          <metadata_protection_kind>SIGN</metadata_protection_kind>\n"
         "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
         "        </topic_rule>\n"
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
         "    <grant name=\"" + role.Name() + "\">\n"
         "      <subject_name>" + subject + "</subject_name>\n"
         "      <validity>\n"
         "        <not_before>" + IsoTime(not_before) + "</not_before>\n"
         "        <not_after>" + IsoTime(not_after) + "</not_after>\n"
         "      </validity>\n"
         "      <allow_rule>\n"
         "        " + DomainsXml(options.domain) + "\n" +
         block("publish", topics.publish) + block("subscribe", topics.subscribe) +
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
  if (o.slave_ids.empty()) problems.push_back("--slaves: expected at least one slave id, found none");
  std::set<int> seen;
  for (int id : o.slave_ids) {
    if (id < 0) problems.push_back("--slaves: expected ids >= 0, found " + std::to_string(id));
    if (!seen.insert(id).second)
      problems.push_back("--slaves: expected distinct ids, found " + std::to_string(id) + " twice");
  }
  if (o.domain < -1 || o.domain > 232) {
    problems.push_back("--domain: expected an integer in [0, 232], found " + std::to_string(o.domain));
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

std::string SecurityRole::Name() const {
  switch (kind) {
    case RoleKind::kMaster: return "master";
    case RoleKind::kProxy: return "proxy";
    case RoleKind::kSlave: return "slave_" + std::to_string(slave_id);
    case RoleKind::kCli: return "cli";
    case RoleKind::kLaunch: return "launch";
    case RoleKind::kMonitor: return "monitor";
  }
  return "?";
}

bool RoleForParticipant(const std::string& name, SecurityRole& role) {
  static const std::pair<const char*, RoleKind> kTable[] = {
      {"teleop_master", RoleKind::kMaster}, {"teleop_proxy", RoleKind::kProxy},
      {"teleop_cli", RoleKind::kCli},       {"teleop_launch", RoleKind::kLaunch},
      {"teleop_echo", RoleKind::kMonitor},  {"teleop_status", RoleKind::kMonitor},
      {"teleop_record", RoleKind::kMonitor}, {"teleop_monitor", RoleKind::kMonitor},
      {"raw_ping", RoleKind::kProxy},
      {"raw_pong", RoleKind::kMaster},
  };
  for (const auto& [node, kind] : kTable) {
    if (name == node) {
      role = SecurityRole{kind, 0};
      return true;
    }
  }
  const std::string slave_prefix = "teleop_slave_";
  if (name.compare(0, slave_prefix.size(), slave_prefix) == 0 && name.size() > slave_prefix.size() &&
      name.size() <= slave_prefix.size() + 9) {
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
    case RoleKind::kMaster: return {{T::kMasterState}, {T::kForceCommand}};
    case RoleKind::kProxy:
      return {{T::kForceCommand, T::kProxyState},
              {T::kMasterState, T::kSlaveState, T::kFixtureCommand, T::kTrajectory}};
    case RoleKind::kSlave: return {{T::kSlaveState}, {T::kProxyState, T::kSlaveCommand}};
    case RoleKind::kCli: return {{T::kFixtureCommand, T::kTrajectory, T::kSlaveCommand}, {}};
    case RoleKind::kLaunch: return {{T::kFixtureCommand, T::kTrajectory}, all};
    case RoleKind::kMonitor: return {{}, all};
  }
  return {};
}

RoleFiles KeystoreFiles(const std::string& dir, const SecurityRole& role) {
  const fs::path root = fs::absolute(dir).lexically_normal();
  const fs::path own = root / role.Name();
  return {(root / "ca_cert.pem").string(), (own / "cert.pem").string(), (own / "key.pem").string(),
          (root / "governance.p7s").string(), (own / "permissions.p7s").string()};
}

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
      throw SecurityError(target.string() + ": exists and is not a keystore (no ca_cert.pem); "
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
    const std::time_t not_after = now + static_cast<std::time_t>(std::lround(options.valid_days * 86400.0));

    Key ca_key = NewEcKey();
    Cert ca = NewCertificate(ca_key.get(), "teleop CA", nullptr, ca_key.get(), options.valid_days);
    WriteNewFile(partial / "ca_cert.pem", CertPem(ca.get()), 0644);
    WriteNewFile(partial / "ca_key.pem", KeyPem(ca_key.get()), 0600);
    const std::string governance = GovernanceXml(options.domain);
    WriteNewFile(partial / "governance.xml", governance, 0644);
    WriteNewFile(partial / "governance.p7s", SignWith(ca.get(), ca_key.get(), governance), 0644);

    std::vector<SecurityRole> roles = {{RoleKind::kMaster, 0}, {RoleKind::kProxy, 0},
                                       {RoleKind::kCli, 0},    {RoleKind::kLaunch, 0},
                                       {RoleKind::kMonitor, 0}};
    for (int id : options.slave_ids) roles.push_back({RoleKind::kSlave, id});
    for (const SecurityRole& role : roles) {
      const fs::path own = partial / role.Name();
      fs::create_directory(own, error);
      if (error) throw SecurityError(own.string() + ": cannot create (" + error.message() + ")");
      fs::permissions(own, fs::perms::owner_all, error);
      Key key = NewEcKey();
      Cert cert = NewCertificate(key.get(), role.Name(), ca.get(), ca_key.get(), options.valid_days);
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
    throw SecurityError(files.permissions + ": validity: expected not_before and not_after as "
                        "YYYY-MM-DDTHH:MM:SS, found '" + validity + "'");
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
  const std::string single = Element(domains, "id");
  bool covered = false;
  if (!single.empty()) {
    covered = single == std::to_string(domain);
  } else {
    const std::string min = Element(domains, "min");
    const std::string max = Element(domains, "max");
    covered = !min.empty() && !max.empty() && std::atoi(min.c_str()) <= domain &&
              domain <= std::atoi(max.c_str());
  }
  if (!covered) {
    throw SecurityError(files.permissions + ": the grant does not cover domain " +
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
