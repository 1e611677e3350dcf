#include "common/dds/security.hpp"

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <ctime>
#include <fstream>
#include <memory>
#include <stdexcept>

namespace swarm::dds {
namespace {

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

[[noreturn]] void fail(const std::string& file, const std::string& why) {
  ERR_clear_error();
  throw std::invalid_argument("security file '" + file + "': " + why);
}

std::string lastSslError() {
  const unsigned long e = ERR_peek_last_error();
  if (e == 0) return "unknown error";
  char text[256];
  ERR_error_string_n(e, text, sizeof text);
  return text;
}

Bio open(const std::string& file) {
  if (!std::ifstream(file).good()) fail(file, "cannot be read (missing? make them with scripts/swarm certs)");
  Bio bio(BIO_new_file(file.c_str(), "r"));
  if (!bio) fail(file, "cannot be opened: " + lastSslError());
  return bio;
}

Cert readCert(const std::string& file) {
  Bio bio = open(file);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(file, "is not a PEM certificate: " + lastSslError());
  return cert;
}

std::string asn1Time(const ASN1_TIME* t) {
  Bio bio(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(bio.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

// A signed (S/MIME) document: its one signature must be the permissions CA's own (not merely a certificate
// that CA issued), and hold for the content.
void checkSigned(const std::string& file, const std::string& ca_file, X509* ca, const char* what) {
  Bio bio = open(file);
  BIO* content = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(bio.get(), &content));
  Bio content_owner(content);
  if (!p7) fail(file, std::string("is not a signed (S/MIME) ") + what + " document: " + lastSslError());
  const std::string not_signed = std::string("the ") + what + " is not signed by the swarm's permissions CA " + ca_file;
  STACK_OF(X509)* signers = PKCS7_get0_signers(p7.get(), nullptr, 0);
  const bool by_ca = signers != nullptr && sk_X509_num(signers) == 1 && X509_cmp(sk_X509_value(signers, 0), ca) == 0;
  sk_X509_free(signers);
  if (!by_ca) fail(file, not_signed + " (another signer)");
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    fail(file, not_signed + ": " + lastSslError());
  }
}

}  // namespace

std::string agentIdentity(unsigned agent_id) { return "agent-" + std::to_string(agent_id); }

Credentials credentialsIn(const std::string& dir, const std::string& identity) {
  Credentials c;
  c.ca = dir + "/ca.pem";
  c.permissions_ca = dir + "/permissions-ca.pem";
  c.governance = dir + "/governance.smime";
  c.certificate = dir + "/" + identity + "/identity.pem";
  c.key = dir + "/" + identity + "/key.pem";
  c.permissions = dir + "/" + identity + "/permissions.smime";
  return c;
}

void checkCredentials(const Credentials& c) {
  ERR_clear_error();
  const Cert ca = readCert(c.ca);
  const Cert permissions_ca = readCert(c.permissions_ca);
  const Cert cert = readCert(c.certificate);
  std::time_t now = std::time(nullptr);
  if (X509_cmp_time(X509_get0_notAfter(cert.get()), &now) < 0) {
    fail(c.certificate, "the certificate expired on " + asn1Time(X509_get0_notAfter(cert.get())));
  }
  if (X509_cmp_time(X509_get0_notBefore(cert.get()), &now) > 0) {
    fail(c.certificate, "the certificate is not valid before " + asn1Time(X509_get0_notBefore(cert.get())));
  }
  {
    Store store(X509_STORE_new());
    X509_STORE_add_cert(store.get(), ca.get());
    StoreCtx ctx(X509_STORE_CTX_new());
    if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1) {
      fail(c.certificate, "cannot be checked: " + lastSslError());
    }
    if (X509_verify_cert(ctx.get()) != 1) {
      fail(c.certificate, std::string("the certificate is not accepted by the swarm's identity CA ") + c.ca + ": " +
                              X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())));
    }
  }
  {
    Bio bio = open(c.key);
    Key key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) fail(c.key, "is not an unencrypted PEM private key: " + lastSslError());
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      fail(c.key, "is not the private key of the certificate " + c.certificate);
    }
  }
  checkSigned(c.governance, c.permissions_ca, permissions_ca.get(), "governance");
  checkSigned(c.permissions, c.permissions_ca, permissions_ca.get(), "permissions");
}

void applySecurity(const Credentials& c, eprosima::fastdds::dds::DomainParticipantQos& qos) {
  auto& p = qos.properties().properties();
  const auto uri = [](const std::string& path) { return "file://" + path; };
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", uri(c.ca));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(c.certificate));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", uri(c.key));
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(c.permissions_ca));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", uri(c.governance));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", uri(c.permissions));
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace swarm::dds
