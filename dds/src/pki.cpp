// The OpenSSL pieces shared by the keystore's creation and its check (pki.hpp).
#include "pki.hpp"

#include <openssl/err.h>
#include <openssl/pem.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace teleop::dds::pki {

namespace fs = std::filesystem;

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

void Fail(const std::string& what) { throw SecurityError(what + " (" + OpenSslError() + ")"); }

std::string BioText(BIO* bio) {
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(bio, &mem);
  return mem == nullptr ? std::string() : std::string(mem->data, mem->length);
}

std::string ReadFile(const std::string& path) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) {
    throw SecurityError(path +
                        ": missing (create the keystore with `teleop keys create DIR`, "
                        "or give the right DIR to --secure / dds.security_dir)");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) throw SecurityError(path + ": cannot read");
  return text.str();
}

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

std::string IsoTime(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%S", &tm);
  return buffer;
}

}  // namespace teleop::dds::pki
