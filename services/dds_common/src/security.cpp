#include "crane/dds/security.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

namespace crane::dds {
namespace {

namespace fs = std::filesystem;

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;

/// OpenSSL's last error as text, and the error queue emptied.
std::string openssl_reason() {
  const unsigned long code = ERR_peek_last_error();
  std::string out = "unknown OpenSSL error";
  if (code != 0) {
    char buffer[256];
    ERR_error_string_n(code, buffer, sizeof buffer);
    out = buffer;
  }
  ERR_clear_error();
  return out;
}

Error file_error(const std::string& path, const std::string& reason) {
  return Error{"security_file", path + ": " + reason};
}

/// The file opened for reading, or why not.
Expected<Bio> open_file(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return file_error(path, "no such file");
  if (!fs::is_regular_file(path, ec)) return file_error(path, "not a regular file");
  std::ifstream probe(path, std::ios::binary);
  if (!probe) return file_error(path, std::string("cannot be read (") + std::strerror(errno) + ")");
  Bio bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) return file_error(path, "cannot be opened (" + openssl_reason() + ")");
  return bio;
}

/// What was written into a memory BIO.
std::string text_of(BIO* mem) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(mem, &data);
  return std::string(data, static_cast<std::size_t>(std::max(0L, n)));
}

std::string asn1_time(const ASN1_TIME* time) {
  Bio mem(BIO_new(BIO_s_mem()));
  if (!mem || ASN1_TIME_print(mem.get(), time) != 1) return "?";
  return text_of(mem.get());
}

Expected<Cert> read_certificate(const std::string& path) {
  auto bio = open_file(path);
  if (!bio) return bio.error();
  Cert cert(PEM_read_bio_X509(bio->get(), nullptr, nullptr, nullptr));
  if (!cert) return file_error(path, "not a PEM certificate (" + openssl_reason() + ")");
  if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) > 0) {
    return file_error(path, "not valid yet (notBefore " + asn1_time(X509_get0_notBefore(cert.get())) + ")");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) < 0) {
    return file_error(path, "expired (notAfter " + asn1_time(X509_get0_notAfter(cert.get())) + ")");
  }
  return cert;
}

std::string rfc2253(X509_NAME* name) {
  Bio mem(BIO_new(BIO_s_mem()));
  if (!mem || X509_NAME_print_ex(mem.get(), name, 0, XN_FLAG_RFC2253) < 0) return "";
  return text_of(mem.get());
}

/// Verifies the S/MIME signature of `path` against the CA in `store`; the signed text.
Expected<std::string> read_signed(const std::string& path, X509_STORE* store, const std::string& ca_file) {
  auto bio = open_file(path);
  if (!bio) return bio.error();
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(bio->get(), &content_raw));
  Bio content(content_raw);
  if (!p7) return file_error(path, "not an S/MIME signed document (" + openssl_reason() + ")");
  Bio out(BIO_new(BIO_s_mem()));
  // The flags Fast DDS 2.9 verifies with (security/accesscontrol/Permissions.cpp).
  if (PKCS7_verify(p7.get(), nullptr, store, content.get(), out.get(), PKCS7_TEXT) != 1) {
    return file_error(path, "signature does not verify against " + ca_file + " (tampered, or signed by another CA: " +
                                openssl_reason() + ")");
  }
  return text_of(out.get());
}

/// `text` with every run of white space after a comma removed (RFC 2253 names compare so).
std::string compact_name(const std::string& text) {
  std::string out;
  bool after_comma = false;
  for (char c : text) {
    if (after_comma && (c == ' ' || c == '\t' || c == '\n')) continue;
    after_comma = c == ',';
    out += c;
  }
  return out;
}

}  // namespace

const std::vector<std::string>& security_roles() {
  static const std::vector<std::string> roles{"dispatcher", "planner", "controller", "simulator", "mes", "operator"};
  return roles;
}

Expected<std::optional<SecurityFiles>> resolve_security(const config::PlantConfig& config, const std::string& role,
                                                        bool network_exposed) {
  const config::DdsConfig& dds = config.dds;
  if (dds.security == "off") return std::optional<SecurityFiles>{};
  std::string security_dir = dds.security_dir;
  if (const char* env = std::getenv("CRANE_SECURITY_DIR"); env != nullptr && *env != '\0') security_dir = env;
  if (security_dir.empty()) {
    if (dds.security == "auto" && network_exposed) {
      return Error{"security_required",
                   config.source + ": dds: the DDS profile reaches beyond loopback, so the bus must be secured: set "
                                   "dds.security_dir (deploy/security/make-plant-certs.sh) or, for an open plant "
                                   "network, dds.security: off"};
    }
    return std::optional<SecurityFiles>{};
  }
  fs::path dir(security_dir);
  if (dir.is_relative() && security_dir == dds.security_dir && config.source != "<built-in>") {
    dir = fs::path(config.source).parent_path() / dir;
  }
  auto files = security_files_in(dir.string(), role);
  if (!files) {
    if (files.error().code != "security_file") return files.error();
    return Error{"security_file", config.source + ": dds.security_dir: " + files.error().message};
  }
  return std::optional<SecurityFiles>{*files};
}

Expected<SecurityFiles> security_files_in(const std::string& directory, const std::string& role) {
  const auto& roles = security_roles();
  if (std::find(roles.begin(), roles.end(), role) == roles.end()) {
    std::string list;
    for (const auto& r : roles) list += (list.empty() ? "" : ", ") + r;
    return Error{"bad_identity", "identity '" + role + "' is not one of " + list};
  }
  std::error_code ec;
  const fs::path dir = fs::absolute(directory, ec).lexically_normal();
  if (!fs::is_directory(dir, ec)) return Error{"security_file", "no such directory '" + dir.string() + "'"};
  SecurityFiles files;
  files.role = role;
  files.dir = dir.string();
  files.ca_cert = (dir / "ca.cert.pem").string();
  files.governance = (dir / "governance.p7s").string();
  files.cert = (dir / (role + ".cert.pem")).string();
  files.key = (dir / (role + ".key.pem")).string();
  files.permissions = (dir / (role + ".permissions.p7s")).string();
  return files;
}

std::optional<Error> check_security_files(const SecurityFiles& files) {
  auto ca = read_certificate(files.ca_cert);
  if (!ca) return ca.error();
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca->get()) != 1) {
    return file_error(files.ca_cert, "cannot be used as a trust anchor (" + openssl_reason() + ")");
  }
  auto cert = read_certificate(files.cert);
  if (!cert) return cert.error();
  StoreCtx ctx(X509_STORE_CTX_new());
  if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert->get(), nullptr) != 1) {
    return file_error(files.cert, "cannot be verified (" + openssl_reason() + ")");
  }
  if (X509_verify_cert(ctx.get()) != 1) {
    return file_error(files.cert, std::string("not issued by ") + files.ca_cert + " (" +
                                      X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())) + ")");
  }
  {
    auto bio = open_file(files.key);
    if (!bio) return bio.error();
    Key key(PEM_read_bio_PrivateKey(bio->get(), nullptr, nullptr, nullptr));
    if (!key) return file_error(files.key, "not a PEM private key without passphrase (" + openssl_reason() + ")");
    if (X509_check_private_key(cert->get(), key.get()) != 1) {
      ERR_clear_error();
      return file_error(files.key, "does not belong to " + files.cert);
    }
  }
  auto governance = read_signed(files.governance, store.get(), files.ca_cert);
  if (!governance) return governance.error();
  if (governance->find("<domain_access_rules>") == std::string::npos) {
    return file_error(files.governance, "signed, but not a DDS Security governance document");
  }
  auto permissions = read_signed(files.permissions, store.get(), files.ca_cert);
  if (!permissions) return permissions.error();
  const std::string subject = rfc2253(X509_get_subject_name(cert->get()));
  if (compact_name(*permissions).find("<subject_name>" + subject + "</subject_name>") == std::string::npos) {
    return file_error(files.permissions, "grants nothing to " + files.cert + "'s subject '" + subject + "'");
  }
  return std::nullopt;
}

void add_security_properties(eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityFiles& files) {
  auto& props = qos.properties().properties();
  // Fast DDS 2.9 takes file:// URIs only, and everything after the first 7 characters as the path.
  auto uri = [](const std::string& path) { return "file://" + path; };
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", uri(files.ca_cert));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(files.cert));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", uri(files.key));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(files.ca_cert));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", uri(files.governance));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", uri(files.permissions));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace crane::dds
