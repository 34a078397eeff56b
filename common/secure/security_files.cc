#include "aero/secure/security_files.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>

namespace aero::secure {
namespace {

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
void bio_free(BIO* b) { BIO_free(b); }
using Bio = std::unique_ptr<BIO, Deleter<BIO, bio_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Crl = std::unique_ptr<X509_CRL, Deleter<X509_CRL, X509_CRL_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

// OpenSSL's own words for why the last call failed ("" when it said nothing).
std::string openssl_reason() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    out = buf;  // the last is the innermost reason
  }
  return out;
}

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw SecurityError(file + ": " + what);
}

Bio open_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(path, "no such file");
  if (!S_ISREG(st.st_mode)) fail(path, "not a regular file");
  if (::access(path.c_str(), R_OK) != 0) fail(path, "not readable by this user");
  Bio b(BIO_new_file(path.c_str(), "r"));
  if (!b) fail(path, "cannot open: " + openssl_reason());
  return b;
}

Cert load_cert(const std::string& path) {
  Bio b = open_file(path);
  Cert c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) fail(path, "not a PEM certificate: " + openssl_reason());
  return c;
}

std::string time_text(const ASN1_TIME* t) {
  Bio b(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(b.get(), t);
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(b.get(), &mem);
  return mem ? std::string(mem->data, mem->length) : "?";
}

std::string subject_rfc2253(X509* c) {
  Bio b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(c), 0, XN_FLAG_RFC2253);
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(b.get(), &mem);
  return mem ? std::string(mem->data, mem->length) : "";
}

// not before / not after of a certificate, against `now`.
void check_validity(X509* c, const std::string& path, std::time_t now) {
  std::time_t t = now;
  if (X509_cmp_time(X509_get0_notBefore(c), &t) > 0) {
    fail(path, "the certificate is not valid before " + time_text(X509_get0_notBefore(c)) +
                   " (field notBefore)");
  }
  if (X509_cmp_time(X509_get0_notAfter(c), &t) < 0) {
    fail(path,
         "the certificate expired on " + time_text(X509_get0_notAfter(c)) + " (field notAfter)");
  }
}

// A store holding one CA certificate (and its CRL, when given).
Store store_of(const std::string& ca_path, const std::string& crl_path) {
  Cert ca = load_cert(ca_path);
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca.get()) != 1) {
    fail(ca_path, "cannot use as a CA: " + openssl_reason());
  }
  if (!crl_path.empty()) {
    Bio b = open_file(crl_path);
    Crl crl(PEM_read_bio_X509_CRL(b.get(), nullptr, nullptr, nullptr));
    if (!crl) fail(crl_path, "not a PEM certificate revocation list: " + openssl_reason());
    X509_STORE_add_crl(store.get(), crl.get());
    X509_STORE_set_flags(store.get(), X509_V_FLAG_CRL_CHECK);
  }
  return store;
}

void check_certificate(const SecurityFiles& f, std::time_t now) {
  Cert cert = load_cert(f.certificate);
  check_validity(cert.get(), f.certificate, now);
  Cert ca = load_cert(f.identity_ca);
  check_validity(ca.get(), f.identity_ca, now);
  Store store = store_of(f.identity_ca, f.crl);
  StoreCtx ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
  X509_STORE_CTX_set_time(ctx.get(), 0, now);
  if (X509_verify_cert(ctx.get()) != 1) {
    const int err = X509_STORE_CTX_get_error(ctx.get());
    const std::string why = X509_verify_cert_error_string(err);
    if (err == X509_V_ERR_CERT_REVOKED)
      fail(f.certificate, "the certificate is revoked in " + f.crl);
    if (err == X509_V_ERR_CRL_HAS_EXPIRED) {
      fail(f.crl,
           "the revocation list has expired (field nextUpdate): make a new one with "
           "`tools/aero secure revoke --dir DIR` (README, \"Security\")");
    }
    fail(f.certificate, "does not verify against " + f.identity_ca + ": " + why);
  }
  Bio kb = open_file(f.private_key);
  Key key(PEM_read_bio_PrivateKey(kb.get(), nullptr, nullptr, nullptr));
  if (!key)
    fail(f.private_key, "not a PEM private key (or one with a password): " + openssl_reason());
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    fail(f.private_key, "is not the key of " + f.certificate);
  }
}

// The signed text of an S/MIME document, once its signature verifies against the CA.
std::string verified_content(const std::string& path, const std::string& ca_path) {
  Store store = store_of(ca_path, "");
  Bio in = open_file(path);
  BIO* content = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content));
  Bio content_owner(content);
  if (!p7) fail(path, "not an S/MIME signed document: " + openssl_reason());
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    fail(path, "the signature does not verify against " + ca_path + " (" + openssl_reason() +
                   "): the document was changed after signing, or signed by another CA");
  }
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(out.get(), &mem);
  return mem ? std::string(mem->data, mem->length) : "";
}

std::string element(const std::string& xml, const std::string& name, const std::string& file,
                    const std::string& field) {
  const std::string open = "<" + name + ">", close = "</" + name + ">";
  const auto a = xml.find(open);
  const auto b = a == std::string::npos ? a : xml.find(close, a);
  if (b == std::string::npos) fail(file, "no " + field + " in the document");
  std::string v = xml.substr(a + open.size(), b - a - open.size());
  const auto first = v.find_first_not_of(" \t\r\n");
  const auto last = v.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? "" : v.substr(first, last - first + 1);
}

// rfc2253 names compared as Fast DDS does: attribute by attribute, spaces around commas ignored.
std::string without_spaces_around_commas(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == ' ' && ((i > 0 && s[i - 1] == ',') || (i + 1 < s.size() && s[i + 1] == ','))) {
      continue;
    }
    out += s[i];
  }
  return out;
}

std::string file_uri(const std::string& path) { return "file://" + path; }

}  // namespace

std::string controller_identity(const std::string& id) { return "controller." + id; }

SecurityFiles files_for(const std::string& dir, const std::string& name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec);
  if (ec) throw SecurityError(dir + ": " + ec.message());
  if (!fs::is_directory(root)) throw SecurityError(dir + ": no such directory");
  SecurityFiles f;
  f.dir = dir;
  f.identity = name;
  f.identity_ca = (root / "ca" / "identity_ca.pem").string();
  f.permissions_ca = (root / "ca" / "permissions_ca.pem").string();
  const fs::path crl = root / "ca" / "identity_crl.pem";
  if (fs::exists(crl)) f.crl = crl.string();
  f.governance = (root / "governance.p7s").string();
  const fs::path id = root / "identities" / name;
  if (!fs::is_directory(id)) {
    throw SecurityError(id.string() + ": no identity '" + name + "' in this lab (make one with " +
                        "`tools/aero secure add`)");
  }
  f.certificate = (id / "cert.pem").string();
  f.private_key = (id / "key.pem").string();
  f.permissions = (id / "permissions.p7s").string();
  return f;
}

std::time_t parse_xml_time(const std::string& text, const std::string& file,
                           const std::string& field) {
  std::tm tm{};
  int consumed = 0;
  if (std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                  &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &consumed) != 6 ||
      static_cast<std::size_t>(consumed) != text.size()) {
    fail(file, "field " + field + " '" + text + "' is not a time YYYY-MM-DDTHH:MM:SS");
  }
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return timegm(&tm);
}

Grant parse_grant(const std::string& xml, const std::string& file) {
  Grant g;
  g.subject_name = element(xml, "subject_name", file, "grant.subject_name");
  g.not_before = element(xml, "not_before", file, "grant.validity.not_before");
  g.not_after = element(xml, "not_after", file, "grant.validity.not_after");
  return g;
}

void check(const SecurityFiles& f, std::time_t now) {
  ERR_clear_error();
  check_certificate(f, now);
  Cert pca = load_cert(f.permissions_ca);
  check_validity(pca.get(), f.permissions_ca, now);
  verified_content(f.governance, f.permissions_ca);
  const std::string xml = verified_content(f.permissions, f.permissions_ca);
  const Grant g = parse_grant(xml, f.permissions);
  Cert cert = load_cert(f.certificate);
  const std::string subject = subject_rfc2253(cert.get());
  if (without_spaces_around_commas(g.subject_name) != without_spaces_around_commas(subject)) {
    fail(f.permissions, "field grant.subject_name '" + g.subject_name + "' is not the subject of " +
                            f.certificate + " ('" + subject + "')");
  }
  if (parse_xml_time(g.not_before, f.permissions, "grant.validity.not_before") > now) {
    fail(f.permissions, "the grant is not valid before " + g.not_before +
                            " UTC (field grant.validity.not_before)");
  }
  if (parse_xml_time(g.not_after, f.permissions, "grant.validity.not_after") < now) {
    fail(f.permissions,
         "the grant expired on " + g.not_after + " UTC (field grant.validity.not_after)");
  }
}

std::vector<std::pair<std::string, std::string>> dds_properties(const SecurityFiles& f) {
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  std::vector<std::pair<std::string, std::string>> p = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {auth + "identity_ca", file_uri(f.identity_ca)},
      {auth + "identity_certificate", file_uri(f.certificate)},
      {auth + "private_key", file_uri(f.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {access + "permissions_ca", file_uri(f.permissions_ca)},
      {access + "governance", file_uri(f.governance)},
      {access + "permissions", file_uri(f.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  if (!f.crl.empty()) p.push_back({auth + "identity_crl", file_uri(f.crl)});
  return p;
}

}  // namespace aero::secure
