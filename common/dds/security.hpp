#pragma once
// DDS Security (docs/design.md, "Security"): which files a participant of a secure swarm uses, their checks,
// and the Fast DDS properties that turn the builtin plugins on (PKI-DH authentication, Access-Permissions,
// AES-GCM-GMAC encryption). `scripts/make-certs DIR AGENT_ID...` writes a swarm's directory:
//   DIR/ca.pem                    the identity CA: issues every participant's certificate
//   DIR/permissions-ca.pem        the permissions CA: issues nothing, signs the governance and the permissions
//   DIR/governance.smime          what is protected (everything: discovery, liveliness, data)
//   DIR/<identity>/identity.pem   the participant's certificate; <identity> is agent-K, world, launcher or spy
//   DIR/<identity>/key.pem        its private key
//   DIR/<identity>/permissions.smime  what it may publish and read in which partitions
//   DIR/.ca/                      the CAs' keys and database (make-certs only; no process reads it)

#include <string>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace swarm::dds {

// The identity names of a swarm's participants.
std::string agentIdentity(unsigned agent_id);  // "agent-K"
inline constexpr const char* kWorldIdentity = "world";
inline constexpr const char* kLauncherIdentity = "launcher";
inline constexpr const char* kSpyIdentity = "spy";

struct Credentials {
  std::string ca, permissions_ca, governance;       // the swarm's
  std::string certificate, key, permissions;        // the identity's
};
// The files of `identity` in the swarm directory `dir` (absolute paths; not checked).
Credentials credentialsIn(const std::string& dir, const std::string& identity);

// Checks what Fast DDS would refuse with no more than a failed create_participant: every file is readable,
// the certificate is signed by the identity CA and valid now, the key is the certificate's, governance and
// permissions are signed by the permissions CA itself. Throws std::invalid_argument naming the file and why.
void checkCredentials(const Credentials& credentials);

// Adds the security plugins' properties for `credentials` to `qos`.
void applySecurity(const Credentials& credentials, eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace swarm::dds
