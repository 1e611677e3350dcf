#pragma once
// Separate hosts: the settings a participant takes on top of its XML profile (usually `network`).
//   --interface NAME|ADDR      the UDP transport only on that interface's IPv4 address (Fast DDS's
//                              interfaceWhiteList), multicast discovery on it, no shared memory
//   --discovery-server IP:PORT discovery through a server instead of multicast (Fast DDS CLIENT, or
//                              SUPER_CLIENT for tools, which must see every endpoint)
//   --peers HOST[,HOST...]     announcements to these hosts only, instead of multicast (Fast DDS's initial
//                              peers: the first 4 participant ids of each host): where multicast does not
//                              carry (a Docker internal network) and a discovery server cannot be used (DDS
//                              Security: Fast DDS 2.9's discovery server has none)
//   swarm-world --serve-discovery PORT
//                              the world's participant is that server (Fast DDS SERVER with the default
//                              server prefix of id 0, the same as `fastdds discovery -i 0`)

#include <string>
#include <vector>

#include "common/dds/options.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace swarm::dds {

// The IPv4 address of `name_or_address` (an interface name, or an address one of this host's interfaces has);
// throws std::invalid_argument naming `where` and listing the interfaces there are.
std::string interfaceAddress(const std::string& name_or_address, const std::string& where);

// "HOST:PORT" -> "IP:PORT" (HOST resolved to IPv4); throws std::invalid_argument naming `where`.
std::string resolveServer(const std::string& host_port, const std::string& where);

// Host names or addresses -> IPv4 addresses. A name that does not resolve yet is retried for up to
// `wait_s` (a container not started yet); throws std::invalid_argument naming `where` and the host.
std::vector<std::string> resolvePeers(const std::vector<std::string>& hosts, const std::string& where, double wait_s);

// Applies options.interface_address, peers, discovery_server and serve_discovery_port to `qos`.
void applyNetwork(const DdsOptions& options, eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace swarm::dds
