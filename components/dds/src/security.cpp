#include <nsteer/dds/security.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace nsteer::dds {

namespace {

namespace fs = std::filesystem;

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using BioPtr = std::unique_ptr<BIO, Deleter<BIO, [](BIO* b) { BIO_free_all(b); }>>;
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;

[[noreturn]] void fail(const std::string& file, const std::string& cause) {
  throw SecurityError(file + ": " + cause);
}

// The newest OpenSSL error queue entry as text ("" when the queue is empty); clears the queue.
std::string openssl_error() {
  const unsigned long code = ERR_peek_last_error();
  ERR_clear_error();
  if (code == 0) return "";
  char buf[256];
  ERR_error_string_n(code, buf, sizeof buf);
  return std::string(" (") + buf + ")";
}

std::string read_file(const std::string& file, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(file, ec)) fail(file, what + " not found");
  if (!fs::is_regular_file(file, ec)) fail(file, what + " is not a regular file");
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "cannot read the " + what + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().empty()) fail(file, what + " is empty");
  return text.str();
}

BioPtr memory_bio(const std::string& text) { return BioPtr(BIO_new_mem_buf(text.data(), static_cast<int>(text.size()))); }

std::string asn1_time(const ASN1_TIME* t) {
  BioPtr out(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(out.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string subject_of(const X509* cert) {
  BioPtr out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

X509Ptr load_certificate(const std::string& file, const std::string& what) {
  const std::string text = read_file(file, what);
  BioPtr bio = memory_bio(text);
  X509Ptr cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) fail(file, "not a PEM X.509 " + what + openssl_error());
  return cert;
}

void check_dates(const std::string& file, const X509* cert, const std::string& what) {
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) > 0) {
    fail(file, what + " is not valid yet (not before " + asn1_time(X509_get0_notBefore(cert)) +
                   "; is this machine's clock right?)");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) < 0) {
    fail(file, what + " expired on " + asn1_time(X509_get0_notAfter(cert)) +
                   " (make new ones with deploy/security/make-certs.sh)");
  }
}

// The content of an S/MIME document signed by `ca` (Fast DDS's signed governance and
// permissions format); throws naming the file when the signature does not verify.
std::string verified_content(const std::string& file, const std::string& what, X509* ca, const std::string& ca_file) {
  const std::string text = read_file(file, what);
  BioPtr bio = memory_bio(text);
  BIO* content_raw = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(bio.get(), &content_raw));
  BioPtr content(content_raw);
  if (!p7) fail(file, what + " is not an S/MIME signed document (make it with make-certs.sh)" + openssl_error());
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    fail(file, what + " is not signed by the CA " + ca_file + openssl_error());
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

// Texts between <tag> and </tag> in `xml`, in order. The documents are make-certs.sh's; this
// is a check of their grants, not a general XML reader.
std::vector<std::string> elements(const std::string& xml, const std::string& tag) {
  std::vector<std::string> out;
  const std::string open = "<" + tag, close = "</" + tag + ">";
  for (std::size_t pos = xml.find(open); pos != std::string::npos; pos = xml.find(open, pos)) {
    const std::size_t start = xml.find('>', pos);
    if (start == std::string::npos) break;
    const std::size_t end = xml.find(close, start);
    if (end == std::string::npos) break;
    out.push_back(xml.substr(start + 1, end - start - 1));
    pos = end + close.size();
  }
  return out;
}

std::string trim(std::string s) {
  auto space = [](unsigned char c) { return std::isspace(c) != 0; };
  s.erase(s.begin(), std::find_if_not(s.begin(), s.end(), space));
  s.erase(std::find_if_not(s.rbegin(), s.rend(), space).base(), s.end());
  return s;
}

// "CN=a, O=b" and "O=b,CN=a" name the same subject: attributes compared as a set.
std::vector<std::string> subject_attributes(const std::string& subject) {
  std::vector<std::string> attrs;
  std::stringstream in(subject);
  for (std::string part; std::getline(in, part, ',');) {
    const std::size_t eq = part.find('=');
    if (eq == std::string::npos) {
      attrs.push_back(trim(part));
      continue;
    }
    std::string key = trim(part.substr(0, eq));
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::toupper(c); });
    attrs.push_back(key + "=" + trim(part.substr(eq + 1)));
  }
  std::sort(attrs.begin(), attrs.end());
  return attrs;
}

std::string utc_now_iso() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

void check_permissions(const SecurityFiles& f, const std::string& xml, const std::string& subject) {
  const std::vector<std::string> grants = elements(xml, "grant");
  if (grants.empty()) fail(f.permissions, "permissions hold no <grant>");
  std::string known;
  for (const auto& grant : grants) {
    const auto names = elements(grant, "subject_name");
    if (names.empty()) continue;
    known += (known.empty() ? "'" : ", '") + trim(names.front()) + "'";
    if (subject_attributes(names.front()) != subject_attributes(subject)) continue;
    const auto before = elements(grant, "not_before");
    const auto after = elements(grant, "not_after");
    const std::string now = utc_now_iso();
    if (!before.empty() && trim(before.front()).substr(0, 19) > now) {
      fail(f.permissions, "the grant for '" + subject + "' is not valid before " + trim(before.front()) + " (UTC now " +
                              now + ")");
    }
    if (!after.empty() && trim(after.front()).substr(0, 19) < now) {
      fail(f.permissions, "the grant for '" + subject + "' expired on " + trim(after.front()) +
                              " (make new ones with deploy/security/make-certs.sh)");
    }
    return;
  }
  fail(f.permissions, "no grant for the subject '" + subject + "' of " + f.certificate + " (grants: " + known +
                          "); permissions and certificate belong to different identities");
}

}  // namespace

SecurityFiles security_files(const std::string& identity_dir) {
  const fs::path id = fs::path(identity_dir).lexically_normal();
  const fs::path id_dir = id.has_filename() ? id : id.parent_path();
  const fs::path top = id_dir.parent_path();
  return {.identity = id_dir.string(),
          .ca = (top / "ca.pem").string(),
          .governance = (top / "governance.p7s").string(),
          .certificate = (id_dir / "cert.pem").string(),
          .private_key = (id_dir / "key.pem").string(),
          .permissions = (id_dir / "permissions.p7s").string()};
}

void check_security_files(const SecurityFiles& f) {
  std::error_code ec;
  if (!fs::is_directory(f.identity, ec)) {
    fail(f.identity, "identity folder not found (make it with deploy/security/make-certs.sh OUTDIR --components \"" +
                         fs::path(f.identity).filename().string() + " ...\")");
  }
  X509Ptr ca = load_certificate(f.ca, "CA certificate");
  check_dates(f.ca, ca.get(), "CA certificate");

  X509Ptr cert = load_certificate(f.certificate, "identity certificate");
  check_dates(f.certificate, cert.get(), "identity certificate");
  {
    EVP_PKEY* ca_key = X509_get0_pubkey(ca.get());
    if (ca_key == nullptr || X509_verify(cert.get(), ca_key) != 1) {
      ERR_clear_error();
      fail(f.certificate, "identity certificate is not signed by the CA " + f.ca);
    }
  }
  {
    const std::string text = read_file(f.private_key, "private key");
    BioPtr bio = memory_bio(text);
    KeyPtr key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
    if (!key) fail(f.private_key, "not a PEM private key (or it is encrypted)" + openssl_error());
    if (X509_check_private_key(cert.get(), key.get()) != 1) {
      ERR_clear_error();
      fail(f.private_key, "private key does not belong to " + f.certificate);
    }
  }
  verified_content(f.governance, "governance", ca.get(), f.ca);
  const std::string permissions = verified_content(f.permissions, "permissions", ca.get(), f.ca);
  check_permissions(f, permissions, subject_of(cert.get()));
}

void apply_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityFiles& f) {
  check_security_files(f);
  auto& props = qos.properties().properties();
  auto set = [&props](const std::string& name, const std::string& value) {
    for (auto& p : props) {
      if (p.name() == name) {
        p.value(value);
        return;
      }
    }
    props.emplace_back(name, value);
  };
  const auto uri = [](const std::string& file) { return "file://" + fs::absolute(file).string(); };
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set("dds.sec.auth.builtin.PKI-DH.identity_ca", uri(f.ca));
  set("dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(f.certificate));
  set("dds.sec.auth.builtin.PKI-DH.private_key", uri(f.private_key));
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set("dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(f.ca));
  set("dds.sec.access.builtin.Access-Permissions.governance", uri(f.governance));
  set("dds.sec.access.builtin.Access-Permissions.permissions", uri(f.permissions));
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

std::string security_identity_from_env() {
  const char* env = std::getenv("NSTEER_SECURITY_IDENTITY");
  return env == nullptr ? std::string() : std::string(env);
}

}  // namespace nsteer::dds
