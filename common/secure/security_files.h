#pragma once
// A lab's DDS-Security material, as `tools/aero secure init` lays it out, and the checks every
// process makes of it before DDS sees it: Fast DDS refuses a bad certificate or permissions
// document too, but only says so in its own log, without the file or the field. Here a refusal
// names both, and the process stops at start (docs/DESIGN.md, "DDS-Security").
//
//   DIR/ca/identity_ca.pem            the identity CA's certificate (who is who)
//   DIR/ca/permissions_ca.pem         the permissions CA's certificate (who may do what)
//   DIR/ca/identity_crl.pem           revoked identities (optional; checked when present)
//   DIR/governance.p7s                the domain's rules, S/MIME signed by the permissions CA
//   DIR/identities/NAME/cert.pem      NAME's certificate, signed by the identity CA
//   DIR/identities/NAME/key.pem       its private key
//   DIR/identities/NAME/permissions.p7s  its grant, S/MIME signed by the permissions CA
//
// NAME is a role: plant, estimator, setpoint, recorder, operator, or controller.<id>.
#include <ctime>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace aero::secure {

class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SecurityFiles {
  std::string dir;       // the lab's directory, as given
  std::string identity;  // NAME
  std::string identity_ca, permissions_ca, crl, governance;
  std::string certificate, private_key, permissions;
};

// The identity of the process that runs controller `id`.
std::string controller_identity(const std::string& id);

// The files of identity `name` in lab `dir` (absolute paths; nothing is read yet).
SecurityFiles files_for(const std::string& dir, const std::string& name);

// Reads and checks every file at time `now`; throws SecurityError "FILE: what (field F)" on the
// first that would make DDS-Security refuse the participant or that is not what it claims:
// a missing or unreadable file; a certificate that is not yet valid, expired, revoked or not
// signed by the identity CA; a key that is not the certificate's; a governance or permissions
// document whose signature does not verify against the permissions CA; a grant for another
// subject, or outside its validity.
void check(const SecurityFiles& files, std::time_t now);

// The properties (name, value) that turn on Fast DDS's built-in plugins with these files:
// PKI-DH authentication, Access-Permissions, AES-GCM-GMAC.
std::vector<std::pair<std::string, std::string>> dds_properties(const SecurityFiles& files);

// Of a permissions document (its signed XML), the grant's subject_name and its validity
// (not_before, not_after as written, "YYYY-MM-DDTHH:MM:SS", UTC). Throws SecurityError naming
// `file` and the missing field.
struct Grant {
  std::string subject_name, not_before, not_after;
};
Grant parse_grant(const std::string& xml, const std::string& file);

// "YYYY-MM-DDTHH:MM:SS" (UTC) as seconds since the epoch; throws SecurityError naming
// `file` and `field` when it is not such a time.
std::time_t parse_xml_time(const std::string& text, const std::string& file,
                           const std::string& field);

}  // namespace aero::secure
