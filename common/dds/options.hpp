#pragma once
// Which DDS domain, QoS profile file and participant profile a process uses. Resolved from command-line
// flags first, then the environment (SWARM_DOMAIN, SWARM_QOS_PROFILE, SWARM_QOS_FILE, Fast DDS's own
// FASTRTPS_DEFAULT_PROFILES_FILE), then the defaults (domain 0, profile "localhost", the source tree's file).

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace CLI {
class App;
}

namespace swarm::dds {

struct DdsOptions {
  int domain = 0;                     // DDS domain id, 0..232 (Fast DDS port mapping limit)
  std::string profile = "localhost";  // participant profile name in the QoS file
  std::string qos_file;               // absolute path of the Fast DDS XML profile file

  // Separate hosts (applied on top of the participant profile, see common/dds/network.hpp):
  std::string interface_address;  // UDP only on this IPv4 address (--interface NAME|ADDR, SWARM_INTERFACE)
  std::string discovery_server;   // "IP:PORT" of a discovery server (--discovery-server, SWARM_DISCOVERY_SERVER)
  std::vector<std::string> peers;  // IPv4 addresses to announce to, besides multicast (--peers, SWARM_PEERS)
  int serve_discovery_port = 0;   // > 0: this participant is the discovery server, on this UDP port
  bool super_client = false;      // a tool: learns every endpoint from the server, not only its matches

  // DDS Security (common/dds/security.hpp): the swarm's credentials directory (--secure DIR,
  // SWARM_SECURITY_DIR; absolute), empty for a plain participant; and whose credentials in it this process
  // uses (agent-K, world, launcher, spy), set by the process.
  std::string security_dir;
  std::string identity;
  bool secure() const { return !security_dir.empty(); }
  // These options with the identity `name`.
  DdsOptions as(std::string name) const {
    DdsOptions named = *this;
    named.identity = std::move(name);
    return named;
  }

  // The scenario's agent ids (empty for a tool that does not know the scenario). With them, every reader
  // takes samples of these ids and of 0 (the world) only, and every reader and writer holds that many
  // instances (common/dds/agent_filter.hpp, common/dds/resource_limits.hpp).
  std::vector<std::uint32_t> agent_ids;
  // These options for a process of a scenario with these agents.
  DdsOptions forAgents(std::vector<std::uint32_t> ids) const {
    DdsOptions sized = *this;
    sized.agent_ids = std::move(ids);
    return sized;
  }

  // Fills unset values from the environment and the defaults, then validates; throws std::invalid_argument
  // naming the variable or flag and why.
  void resolve(std::optional<int> domain_flag, const std::string& profile_flag, const std::string& file_flag);
  // The same for the network settings: an interface name becomes its IPv4 address, a server's host name its
  // address.
  void resolveNetwork(const std::string& interface_flag, const std::string& server_flag,
                      const std::string& peers_flag = "");
  // The same for the security directory: it must exist.
  void resolveSecurity(const std::string& secure_flag);
};

// Adds --domain, --qos-profile and --qos-file to `app`; after app.parse(), call finish() to resolve them.
class DdsFlags {
 public:
  // `default_profile`: the participant profile when neither --qos-profile nor SWARM_QOS_PROFILE says.
  explicit DdsFlags(std::string default_profile = "localhost") : default_profile_(std::move(default_profile)) {}
  void addTo(CLI::App& app);
  DdsOptions finish() const;

 private:
  std::string default_profile_;
  std::optional<int> domain_;
  std::string profile_;
  std::string file_;
  std::string interface_;
  std::string server_;
  std::string peers_;
  std::string secure_;
};

// Claims a DDS domain id in [lo, hi] that no other process of this machine has claimed through this function
// (a lock file per id under /tmp, held until the process exits), so that simultaneous missions and tests
// never see each other. Throws std::runtime_error when all are taken.
int claimFreeDomain(int lo, int hi);

// The default QoS file: share/skyswarm/qos/skyswarm_qos.xml next to the running binary (common/core/paths.hpp).
std::string defaultQosFile();

}  // namespace swarm::dds
