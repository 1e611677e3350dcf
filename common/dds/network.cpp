#include "common/dds/network.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netdb.h>
#include <netinet/in.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

namespace swarm::dds {
namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;

namespace {

// Interface name -> its IPv4 address, for every interface that has one.
std::map<std::string, std::string> ipv4Interfaces() {
  std::map<std::string, std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = "";
    inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr, text, sizeof text);
    out.emplace(i->ifa_name, text);
  }
  freeifaddrs(list);
  return out;
}

int parsePort(const std::string& text, const std::string& where) {
  char* end = nullptr;
  const long port = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || port < 1 || port > 65535) {
    throw std::invalid_argument(where + ": '" + text + "' is not a UDP port in [1, 65535]");
  }
  return static_cast<int>(port);
}

// `host`'s IPv4 address, if it resolves.
std::optional<std::string> resolveIpv4(const std::string& host) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* result = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &result) != 0 || result == nullptr) return std::nullopt;
  char text[INET_ADDRSTRLEN] = "";
  inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(result->ai_addr)->sin_addr, text, sizeof text);
  freeaddrinfo(result);
  return std::string(text);
}

}  // namespace

std::string interfaceAddress(const std::string& name_or_address, const std::string& where) {
  const auto interfaces = ipv4Interfaces();
  if (auto it = interfaces.find(name_or_address); it != interfaces.end()) return it->second;
  for (const auto& [name, address] : interfaces) {
    if (address == name_or_address) return address;
  }
  std::string known;
  for (const auto& [name, address] : interfaces) known += " " + name + " (" + address + ")";
  throw std::invalid_argument(where + ": '" + name_or_address +
                              "' is neither an interface with an IPv4 address nor the address of one; this host has:" +
                              (known.empty() ? " none" : known));
}

std::string resolveServer(const std::string& host_port, const std::string& where) {
  const auto colon = host_port.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw std::invalid_argument(where + ": '" + host_port + "' is not HOST:PORT");
  }
  const std::string host = host_port.substr(0, colon);
  const int port = parsePort(host_port.substr(colon + 1), where);
  const auto address = resolveIpv4(host);
  if (!address) throw std::invalid_argument(where + ": cannot resolve host '" + host + "' to an IPv4 address");
  return *address + ":" + std::to_string(port);
}

std::vector<std::string> resolvePeers(const std::vector<std::string>& hosts, const std::string& where,
                                      double wait_s) {
  std::vector<std::string> out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  for (const std::string& host : hosts) {
    if (host.empty()) throw std::invalid_argument(where + ": an empty host name");
    while (true) {
      if (const auto address = resolveIpv4(host)) {
        out.push_back(*address);
        break;
      }
      if (std::chrono::steady_clock::now() >= deadline) {
        throw std::invalid_argument(where + ": cannot resolve peer host '" + host + "' to an IPv4 address");
      }
      static bool said = false;
      if (!said) {
        said = true;
        std::fprintf(stderr, "%s: peer host '%s' does not resolve (yet); trying again for up to %.0f s\n",
                     where.c_str(), host.c_str(), wait_s);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  }
  return out;
}

void applyNetwork(const DdsOptions& options, fdds::DomainParticipantQos& qos) {
  if (!options.interface_address.empty()) {
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back(options.interface_address);
    // Below an Ethernet MTU: a large sample (a scan is ~100 kB) is then cut into RTPS fragments of one datagram
    // each, so a lost packet costs one fragment, repaired alone. With the default 64 kB messages the kernel
    // cuts each message into ~45 IP fragments, and losing any of them loses the whole message: at 30 % loss no
    // scan got through, and the repairs flooded the link.
    // DDS Security's authentication handshake is one message of several kB (certificates, permissions) that
    // Fast DDS 2.9 does not fragment ("Cannot serialize ParticipantGenericMessage" with 1400): secure, the
    // messages may be 16 kB, and a lost packet costs up to 12 IP fragments' worth.
    udp->maxMessageSize = options.secure() ? 16000 : 1400;
    // A link with delay holds a bandwidth-delay product of datagrams in the kernel, counted against the
    // socket's send buffer: at 100 ms, the world's scans and ground truth for two vehicles (about 2 MB/s in
    // 1400-byte datagrams) are over 300 kB in flight, past the default 208 kB, and a blocking send then held the
    // world's loop up to 0.3 s per tick (0.45x real time). A larger buffer (the kernel caps it at
    // net.core.wmem_max), and a full one drops the datagram, which reliable topics repair, instead of blocking.
    udp->sendBufferSize = 4 * 1024 * 1024;
    udp->non_blocking_send = true;
    qos.transport().user_transports.clear();
    qos.transport().user_transports.push_back(udp);
    qos.transport().use_builtin_transports = false;  // no shared memory: hosts do not share /dev/shm
  }
  for (const std::string& peer : options.peers) {
    // No port: Fast DDS announces to the well-known metatraffic ports of the first participant ids there.
    frtps::Locator_t locator;
    frtps::IPLocator::setIPv4(locator, peer);
    locator.port = 0;
    qos.wire_protocol().builtin.initialPeersList.push_back(locator);
  }
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  if (options.serve_discovery_port > 0) {
    discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::SERVER;
    frtps::GuidPrefix_t prefix;
    eprosima::fastdds::rtps::get_server_client_default_guidPrefix(0, prefix);
    qos.wire_protocol().prefix = prefix;
    frtps::Locator_t listen;
    frtps::IPLocator::setIPv4(listen, options.interface_address.empty() ? "0.0.0.0" : options.interface_address);
    listen.port = static_cast<std::uint32_t>(options.serve_discovery_port);
    qos.wire_protocol().builtin.metatrafficUnicastLocatorList.clear();
    qos.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(listen);
  } else if (!options.discovery_server.empty()) {
    const auto colon = options.discovery_server.rfind(':');
    eprosima::fastdds::rtps::RemoteServerAttributes server;
    eprosima::fastdds::rtps::get_server_client_default_guidPrefix(0, server.guidPrefix);
    frtps::Locator_t locator;
    frtps::IPLocator::setIPv4(locator, options.discovery_server.substr(0, colon));
    locator.port = static_cast<std::uint32_t>(std::stoi(options.discovery_server.substr(colon + 1)));
    server.metatrafficUnicastLocatorList.push_back(locator);
    discovery.discoveryProtocol = options.super_client ? eprosima::fastrtps::rtps::DiscoveryProtocol_t::SUPER_CLIENT
                                                       : eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    discovery.m_DiscoveryServers.clear();
    discovery.m_DiscoveryServers.push_back(server);
  }
}

}  // namespace swarm::dds
