// DDS Security for nsteer participants (deploy/README.md, "DDS Security").
//
// An identity is a folder made by deploy/security/make-certs.sh, <dir>/<name>, holding
// cert.pem (CN=<name>,O=nsteer, signed by the CA), key.pem and permissions.p7s (signed by the
// CA); the CA certificate and the signed governance document are shared by every identity and
// sit one level up: <dir>/ca.pem, <dir>/governance.p7s. apply_security() switches a participant
// to Fast DDS's builtin plugins: authentication builtin.PKI-DH, access control
// builtin.Access-Permissions, encryption builtin.AES-GCM-GMAC.
//
// Fast DDS reports a bad file only as "Security plugin failed" and a refused participant, so
// check_security_files() runs the same checks first with OpenSSL and names the file and cause.
#pragma once

#include <stdexcept>
#include <string>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace nsteer::dds {

// A security file is missing, unreadable, malformed, expired, not signed by the CA, or the
// permissions do not grant this identity. A configuration error: component_main exits 2.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SecurityFiles {
  std::string identity;     // folder of the identity, e.g. /etc/nsteer/security/controller
  std::string ca;           // identity CA and permissions CA: <identity>/../ca.pem
  std::string governance;   // <identity>/../governance.p7s
  std::string certificate;  // <identity>/cert.pem
  std::string private_key;  // <identity>/key.pem
  std::string permissions;  // <identity>/permissions.p7s
};

// The files of an identity folder (make-certs.sh layout). Nothing is read.
SecurityFiles security_files(const std::string& identity_dir);

// With OpenSSL: every file readable and parseable; the CA and the certificate within their
// validity now; the certificate signed by the CA and matching the private key; governance and
// permissions S/MIME documents signed by the CA; the permissions hold a grant whose
// subject_name is the certificate's subject and whose validity covers now. Throws
// SecurityError "<file>: <cause>".
void check_security_files(const SecurityFiles& files);

// check_security_files(), then the dds.sec.* properties of the three builtin plugins.
void apply_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityFiles& files);

// The identity folder a participant of this process should use when its options name none:
// $NSTEER_SECURITY_IDENTITY (component_main sets it for a launch file with `security`, so that
// a second participant of the process — the recorder's — uses the same identity; an operator
// sets it for the nsteer command line). Empty: no security.
std::string security_identity_from_env();

}  // namespace nsteer::dds
