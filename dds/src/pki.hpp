#pragma once
// The OpenSSL pieces that creating a keystore (keystore.cpp) and checking one (security.cpp)
// share: owners of the OpenSSL objects, error text, PEM files, certificate subjects, times.
// Internal to teleop_dds.

#include <teleop/dds/security.hpp>

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <ctime>
#include <memory>
#include <string>

namespace teleop::dds::pki {

// RAII for the OpenSSL objects used here.
struct BioFree {
  void operator()(BIO* p) const { BIO_free_all(p); }
};
struct KeyFree {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
};
struct X509Free {
  void operator()(X509* p) const { X509_free(p); }
};
struct StoreFree {
  void operator()(X509_STORE* p) const { X509_STORE_free(p); }
};
struct StoreCtxFree {
  void operator()(X509_STORE_CTX* p) const { X509_STORE_CTX_free(p); }
};
struct Pkcs7Free {
  void operator()(PKCS7* p) const { PKCS7_free(p); }
};
struct NameFree {
  void operator()(X509_NAME* p) const { X509_NAME_free(p); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Key = std::unique_ptr<EVP_PKEY, KeyFree>;
using Cert = std::unique_ptr<X509, X509Free>;
using Store = std::unique_ptr<X509_STORE, StoreFree>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, StoreCtxFree>;
using Pkcs7 = std::unique_ptr<PKCS7, Pkcs7Free>;

/// The queued OpenSSL errors as text (and the queue cleared).
std::string OpenSslError();
/// Throws SecurityError(`what` + the OpenSSL errors).
[[noreturn]] void Fail(const std::string& what);
/// The contents of a memory BIO.
std::string BioText(BIO* bio);
/// The whole file; SecurityError naming it (and what to do) when missing or unreadable.
std::string ReadFile(const std::string& path);
/// The PEM certificate or private key in `path`; SecurityError naming the file.
Cert LoadCertificate(const std::string& path);
Key LoadPrivateKey(const std::string& path);
/// The subject exactly as `openssl x509 -noout -subject -nameopt RFC2253` prints it (Fast DDS
/// compares the permissions' subject_name with this text).
std::string SubjectRfc2253(X509* cert);
/// "YYYY-MM-DDTHH:MM:SS" in UTC (the permissions' validity format).
std::string IsoTime(std::time_t t);

}  // namespace teleop::dds::pki
