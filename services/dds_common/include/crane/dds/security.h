#pragma once
// DDS Security for a crane system participant: which identity it takes, where the files are, a
// start-up check of every file, and the Fast DDS properties that switch the plugins on.
//
// A plant's security directory (deploy/security/make-plant-certs.sh fills it) holds
//   ca.cert.pem               the plant CA (identity CA and permissions CA)
//   governance.p7s            the domain's governance, signed by the CA
//   ROLE.cert.pem, ROLE.key.pem, ROLE.permissions.p7s   per role
// for the roles dispatcher, planner, controller, simulator and mes. Each service takes its own
// role; cranectl and the client library take mes unless told otherwise.
//
// Fast DDS 2.9 reports a bad file only as "cannot create participant", if at all (a permissions
// file signed by another CA, an expired certificate). check_security_files() therefore reads
// every file itself first, with OpenSSL, and names the file and the reason.

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <optional>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/util/expected.h"

namespace crane::dds {

/// The identities a security directory provides.
const std::vector<std::string>& security_roles();

/// The files one identity uses, absolute paths.
struct SecurityFiles {
  std::string role;
  std::string dir;
  std::string ca_cert;      ///< ca.cert.pem
  std::string governance;   ///< governance.p7s
  std::string cert;         ///< ROLE.cert.pem
  std::string key;          ///< ROLE.key.pem
  std::string permissions;  ///< ROLE.permissions.p7s
};

/// The files of `role` in `dir` (absolute, or relative to the working directory).
/// Errors: "bad_identity" (not one of security_roles()), "security_file" (no such directory).
Expected<SecurityFiles> security_files_in(const std::string& dir, const std::string& role);

/// What the plant file asks for, resolved ($CRANE_SECURITY_DIR, when set, stands for
/// dds.security_dir, relative to the working directory; dds.security: off still wins): nullopt for an open bus, else the files of `role`.
/// `network_exposed` says whether the participant's transports reach beyond 127.0.0.0/8: under
/// dds.security "auto" such a participant without a security_dir is refused ("security_required").
/// Errors: "security_required", and those of security_files_in() (dds.security_dir is relative to
/// the plant file).
Expected<std::optional<SecurityFiles>> resolve_security(const config::PlantConfig& config, const std::string& role,
                                                        bool network_exposed);

/// Reads every file of `files` and checks it: readable, parseable, certificates within their
/// validity and signed by the CA, the key belonging to the certificate, governance and permissions
/// signed by the CA (S/MIME), the permissions granting this certificate's subject. The first
/// problem found, as "security_file" with the file's path and the reason.
std::optional<Error> check_security_files(const SecurityFiles& files);

/// Adds the PKI-DH / Access-Permissions / AES-GCM-GMAC plugin properties for `files` to `qos`.
void add_security_properties(eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityFiles& files);

}  // namespace crane::dds
