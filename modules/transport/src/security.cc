// DDS Security for sweep's participants: the enclave's files from an SROS2-layout keystore
// become the participant's security properties (DDS Security 1.1, section 9), and Cyclone's
// refusals are turned into messages that name the file and the reason.
#include "security.h"

#include <dds/dds.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <regex>
#include <thread>
#include <ctime>
#include <cstdio>

#include "dds_util.h"
#include "sweep/core/check.h"
#include "sweep/core/log.h"

namespace sweep::transport {

namespace {
std::mutex g_enclave_mu;
std::string g_enclave;
std::map<int, std::string> g_domain_enclaves;  // domain -> the enclave directory it runs as

std::string EnvOr(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

void CheckReadable(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    SWEEP_THROW(Status::kInvalidArgument, "security: {} '{}' does not exist (make the keystore with "
                "scripts/sweep-keys)", what, path);
  if (::access(path.c_str(), R_OK) != 0)
    SWEEP_THROW(Status::kInvalidArgument, "security: cannot read {} '{}': {} (the keys of an enclave "
                "must be readable by the user the program runs as)", what, path, std::strerror(errno));
}

// Cyclone reports a refused participant on its log ("... (code: 146)"); the code says which
// document or certificate is wrong.
// Only the creating thread's messages are kept (creation is synchronous); every message still
// goes to stderr as Cyclone's own sink would write it, so nothing is swallowed.
struct Captured {
  std::mutex mu;
  std::thread::id creator;
  std::string text;
};

extern "C" void CaptureLog(void* ptr, const dds_log_data_t* data) {
  auto* c = static_cast<Captured*>(ptr);
  std::size_t n = data->size;
  while (n > 0 && data->message[n - 1] == '\n') --n;
  std::fprintf(stderr, "cyclonedds: %.*s\n", static_cast<int>(n), data->message);
  if (std::this_thread::get_id() != c->creator) return;
  std::lock_guard<std::mutex> lk(c->mu);
  if (c->text.size() < 16384) {
    c->text.append(data->message, n);
    c->text.push_back('\n');
  }
}

// Does Cyclone's text say that security refused the participant (rather than, say, the
// network configuration)?
bool IsSecurityRefusal(const std::string& t) {
  for (const char* k : {"(code: ", "ermission", "ertificate", "overnance", "PKCS7", "dentity", "ecurity"})
    if (t.find(k) != std::string::npos) return true;
  return false;
}

// The certificate's notAfter as "2027-12-22 11:54:54 UTC" and the seconds left (< 0 expired);
// {"", 0} when it cannot be read.
std::pair<std::string, long> CertificateExpiry(const std::string& pem) {
  BIO* in = BIO_new_file(pem.c_str(), "r");
  if (!in) return {"", 0};
  X509* x = PEM_read_bio_X509(in, nullptr, nullptr, nullptr);
  BIO_free(in);
  if (!x) return {"", 0};
  int days = 0, secs = 0;
  std::string when;
  if (ASN1_TIME_diff(&days, &secs, nullptr, X509_get0_notAfter(x)) == 1) {
    struct tm tm {};
    if (ASN1_TIME_to_tm(X509_get0_notAfter(x), &tm) == 1) {
      char buf[64];
      std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
      when = buf;
    }
  }
  X509_free(x);
  return {when, static_cast<long>(days) * 86400 + secs};
}

// Verifies an S/MIME signed document against the permissions CA as the access-control plugin
// does; "" when it verifies, else why not (tampered, or signed by someone else).
std::string VerifySigned(const std::string& p7s, const std::string& ca_file) {
  ERR_clear_error();
  BIO* in = BIO_new_file(p7s.c_str(), "r");
  if (!in) return "cannot be opened";
  BIO* content = nullptr;
  PKCS7* p7 = SMIME_read_PKCS7(in, &content);
  BIO_free(in);
  if (!p7) {
    BIO_free(content);
    return "is not an S/MIME signed document";
  }
  X509_STORE* store = X509_STORE_new();
  std::string why;
  if (X509_STORE_load_file(store, ca_file.c_str()) != 1) {
    why = "cannot be checked: the permissions CA " + ca_file + " cannot be loaded";
  } else {
    BIO* out = BIO_new(BIO_s_mem());
    if (PKCS7_verify(p7, nullptr, store, content, out, PKCS7_TEXT) != 1) {
      const unsigned long e = ERR_peek_last_error();
      const int reason = ERR_GET_REASON(e);
      if (reason == PKCS7_R_CERTIFICATE_VERIFY_ERROR)
        why = "is signed by a CA other than the permissions CA " + ca_file;
      else if (reason == PKCS7_R_DIGEST_FAILURE || reason == PKCS7_R_SIGNATURE_FAILURE)
        why = "has been changed after it was signed (its signature does not match its content)";
      else
        why = std::string("does not verify: ") + (ERR_reason_error_string(e) ? ERR_reason_error_string(e) : "unknown reason");
    }
    BIO_free(out);
  }
  X509_STORE_free(store);
  PKCS7_free(p7);
  BIO_free(content);
  ERR_clear_error();
  return why;
}

std::string Explain(const std::string& cyclone, const EnclaveFiles& f, int domain) {
  int code = 0;  // the last code Cyclone gave
  const std::regex re(R"(\(code: ([0-9]+)\))");
  for (std::sregex_iterator it(cyclone.begin(), cyclone.end(), re), end; it != end; ++it) code = std::stoi((*it)[1]);
  auto has = [&](const char* s) { return cyclone.find(s) != std::string::npos; };
  // Certificate checks come with code 200 ("undefined") and OpenSSL's text: give them theirs.
  if (has("certificate has expired")) code = 123;
  else if (has("certificate is not yet valid")) code = 122;
  else if (has("unable to get local issuer certificate") || has("certificate signature failure")) code = 121;
  switch (code) {
    case 117: return "a file of the enclave cannot be opened (" + cyclone + ")";
    case 121:
    case 133:
      return fmt::format("the certificate {} is not signed by the identity CA {} (or is not a valid "
                         "certificate)", f.certificate, f.identity_ca);
    case 122: return fmt::format("the certificate {} is not valid yet (its start date is in the future)", f.certificate);
    case 123: return fmt::format("the certificate {} has expired (make a new one with scripts/sweep-keys)", f.certificate);
    case 127: {
      for (const std::string* doc : {&f.governance, &f.permissions}) {
        const std::string why = VerifySigned(*doc, f.permissions_ca);
        if (!why.empty()) return *doc + " " + why;
      }
      return fmt::format("a signed document does not verify against the permissions CA {}: {} or {}",
                         f.permissions_ca, f.governance, f.permissions);
    }
    case 137: return fmt::format("the governance {} cannot be parsed", f.governance);
    case 138: return fmt::format("the permissions {} cannot be parsed", f.permissions);
    case 140: return fmt::format("the permissions {} grant nothing on DDS domain {}", f.permissions, domain);
    case 141:
      return fmt::format("the governance {} has no rule for DDS domain {} (make the keystore with "
                         "--domains covering it)", f.governance, domain);
    case 146:
      return fmt::format("the subject_name in the permissions {} does not match the subject of the "
                         "certificate {} (they must be equal, as `openssl x509 -noout -subject -nameopt "
                         "RFC2253` prints it)", f.permissions, f.certificate);
    case 147: return fmt::format("the grant in the permissions {} has expired", f.permissions);
    case 148: return fmt::format("the grant in the permissions {} is not valid yet", f.permissions);
    case 149: return fmt::format("the permissions {} have no grant for this certificate's subject", f.permissions);
    default: break;
  }
  if (has("PKCS7") || has("smime") || has("SMIME"))
    return fmt::format("a signed document does not verify against the permissions CA {} (tampered, or "
                       "signed by another CA): {} or {}", f.permissions_ca, f.permissions, f.governance);
  if (has("private key") || has("Private key"))
    return fmt::format("the private key {} cannot be used with the certificate {}", f.private_key, f.certificate);
  return cyclone.empty() ? std::string("the security plugins refused the enclave (no reason given)") : cyclone;
}

std::string FileUri(const std::string& path) { return "file:" + path; }
}  // namespace

EnclaveFiles ResolveEnclave(const std::string& keystore, const std::string& enclave) {
  SWEEP_THROW_UNLESS(!keystore.empty(), "security: --keystore (or SWEEP_KEYSTORE) is required with "
                     "--enclave '{}'", enclave);
  SWEEP_THROW_UNLESS(!enclave.empty(), "security: --enclave (or SWEEP_ENCLAVE) is required with "
                     "--keystore '{}' (e.g. /sweep/robot1/sweepd or /sweep/operator)", keystore);
  SWEEP_THROW_UNLESS(enclave.front() == '/' && enclave.find("..") == std::string::npos &&
                         enclave.find("//") == std::string::npos && enclave.back() != '/',
                     "security: enclave '{}' must be an absolute name like /sweep/robot1/sweepd", enclave);
  std::error_code ec;
  SWEEP_THROW_UNLESS(std::filesystem::is_directory(keystore, ec),
                     "security: keystore '{}' is not a directory (make one with scripts/sweep-keys)", keystore);
  EnclaveFiles f;
  f.dir = std::filesystem::absolute(keystore).lexically_normal().string() + "/enclaves" + enclave;
  SWEEP_THROW_UNLESS(std::filesystem::is_directory(f.dir, ec),
                     "security: keystore '{}' has no enclave '{}' (no directory {}; scripts/sweep-keys "
                     "--robot ID makes /sweep/ID/sweepd, /sweep/ID/bridge, /sweep/operator and /sweep/viewer)",
                     keystore, enclave, f.dir);
  f.identity_ca = f.dir + "/identity_ca.cert.pem";
  f.certificate = f.dir + "/cert.pem";
  f.private_key = f.dir + "/key.pem";
  f.permissions_ca = f.dir + "/permissions_ca.cert.pem";
  f.governance = f.dir + "/governance.p7s";
  f.permissions = f.dir + "/permissions.p7s";
  CheckReadable(f.identity_ca, "identity CA certificate");
  CheckReadable(f.certificate, "certificate");
  CheckReadable(f.private_key, "private key");
  CheckReadable(f.permissions_ca, "permissions CA certificate");
  CheckReadable(f.governance, "governance");
  CheckReadable(f.permissions, "permissions");
  return f;
}

void SecurityFromEnv(ParticipantOptions& o) {
  if (o.keystore.empty()) o.keystore = EnvOr("SWEEP_KEYSTORE");
  if (o.enclave.empty()) o.enclave = EnvOr("SWEEP_ENCLAVE");
}

void UseServiceEnclave(ParticipantOptions& o, const std::string& robot, const std::string& service) {
  SecurityFromEnv(o);
  const std::string own = "/sweep/" + robot + "/" + service;
  if (!o.keystore.empty() && o.enclave.empty()) o.enclave = own;
  if (!o.enclave.empty() && o.enclave != own)
    log::Warn("security: running as enclave {}, not this robot's {} (SWEEP_ENCLAVE or --enclave): it has that "
              "enclave's rights, not a {}'s", o.enclave, own, service);
}

std::string CurrentEnclave() {
  std::lock_guard<std::mutex> lk(g_enclave_mu);
  return g_enclave;
}

namespace detail {

dds_entity_t CreateSecureParticipant(int domain, const EnclaveFiles& f, const std::string& enclave) {
  // One lock across check, creation and record: Cyclone 0.10 keeps one security configuration
  // per domain in a process, so a second participant with other files would silently run with
  // the first one's identity; and the log sink is process-wide.
  static std::mutex create_mu;
  std::lock_guard<std::mutex> create_lock(create_mu);
  {
    std::lock_guard<std::mutex> lk(g_enclave_mu);
    auto it = g_domain_enclaves.find(domain);
    if (it != g_domain_enclaves.end() && it->second != f.dir)
      SWEEP_THROW(Status::kInvalidArgument, "security: this process already runs DDS domain {} as {}; one "
                  "enclave per process and domain (asked for {})", domain, it->second, f.dir);
  }
  Qos q;
  dds_qset_prop(q.get(), "dds.sec.auth.library.path", "dds_security_auth");
  dds_qset_prop(q.get(), "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(q.get(), "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(q.get(), "dds.sec.crypto.library.path", "dds_security_crypto");
  dds_qset_prop(q.get(), "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(q.get(), "dds.sec.crypto.library.finalize", "finalize_crypto");
  dds_qset_prop(q.get(), "dds.sec.access.library.path", "dds_security_ac");
  dds_qset_prop(q.get(), "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(q.get(), "dds.sec.access.library.finalize", "finalize_access_control");
  dds_qset_prop(q.get(), "dds.sec.auth.identity_ca", FileUri(f.identity_ca).c_str());
  dds_qset_prop(q.get(), "dds.sec.auth.identity_certificate", FileUri(f.certificate).c_str());
  dds_qset_prop(q.get(), "dds.sec.auth.private_key", FileUri(f.private_key).c_str());
  dds_qset_prop(q.get(), "dds.sec.access.permissions_ca", FileUri(f.permissions_ca).c_str());
  dds_qset_prop(q.get(), "dds.sec.access.governance", FileUri(f.governance).c_str());
  dds_qset_prop(q.get(), "dds.sec.access.permissions", FileUri(f.permissions).c_str());

  Captured cap;
  cap.creator = std::this_thread::get_id();
  dds_set_log_sink(&CaptureLog, &cap);
  const dds_entity_t h = dds_create_participant(static_cast<dds_domainid_t>(domain), q.get(), nullptr);
  dds_set_log_sink(nullptr, nullptr);
  if (h < 0) {
    std::string text;
    {
      std::lock_guard<std::mutex> lk(cap.mu);
      text = cap.text;
    }
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    if (!IsSecurityRefusal(text)) {
      const char* uri = std::getenv("CYCLONEDDS_URI");
      SWEEP_THROW(Status::kUnavailable, "cannot join DDS domain {} (secured as {}): {}{} (CYCLONEDDS_URI={}; a "
                  "SocketReceiveBufferSize min above net.core.rmem_max makes this fail)", domain, enclave,
                  dds_strretcode(h), text.empty() ? "" : ": " + text, uri ? uri : "(unset)");
    }
    SWEEP_THROW(Status::kInvalidArgument, "security: enclave '{}' refused on DDS domain {}: {}", enclave,
                domain, Explain(text, f, domain));
  }
  {
    std::lock_guard<std::mutex> lk(g_enclave_mu);
    g_enclave = enclave;
    g_domain_enclaves[domain] = f.dir;
  }
  const auto [until, left] = CertificateExpiry(f.certificate);
  log::Info("DDS Security on: enclave {} ({}), certificate valid until {}", enclave, f.dir,
            until.empty() ? "(unreadable)" : until);
  if (!until.empty() && left < 14L * 86400)
    log::Warn("security: the certificate {} expires in {:.1f} days ({}): when it does, this program is cut off "
              "from every peer; renew the enclave with scripts/sweep-keys", f.certificate, left / 86400.0, until);
  return h;
}

}  // namespace detail
}  // namespace sweep::transport
