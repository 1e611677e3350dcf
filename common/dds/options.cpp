#include "common/dds/options.hpp"

#include "common/core/paths.hpp"
#include "common/dds/network.hpp"

#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace swarm::dds {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::string(v) : std::string();
}

int parseDomain(const std::string& text, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno != 0) {
    throw std::invalid_argument(where + ": '" + text + "' is not an integer domain id");
  }
  if (v < 0 || v > 232) throw std::invalid_argument(where + ": domain id " + text + " is outside [0, 232]");
  return static_cast<int>(v);
}

}  // namespace

std::string defaultQosFile() { return shareDir() + "/qos/skyswarm_qos.xml"; }

int claimFreeDomain(int lo, int hi) {
  const int span = hi - lo + 1;
  const int first = static_cast<int>(getpid() % span);
  for (int i = 0; i < span; ++i) {
    const int domain = lo + (first + i) % span;
    const std::string path = "/tmp/skyswarm-domain-" + std::to_string(domain) + ".lock";
    const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) return domain;  // fd stays open: released when the process exits
    close(fd);
  }
  throw std::runtime_error("no free DDS domain id in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

void DdsOptions::resolve(std::optional<int> domain_flag, const std::string& profile_flag,
                         const std::string& file_flag) {
  if (domain_flag) {
    if (*domain_flag < 0 || *domain_flag > 232) {
      throw std::invalid_argument("--domain: domain id " + std::to_string(*domain_flag) + " is outside [0, 232]");
    }
    domain = *domain_flag;
  } else if (const std::string text = env("SWARM_DOMAIN"); !text.empty()) {
    domain = parseDomain(text, "SWARM_DOMAIN");
  }

  if (!profile_flag.empty()) {
    profile = profile_flag;
  } else if (const std::string name = env("SWARM_QOS_PROFILE"); !name.empty()) {
    profile = name;
  }

  std::string where = "--qos-file";
  if (!file_flag.empty()) {
    qos_file = file_flag;
  } else if (const std::string swarm_file = env("SWARM_QOS_FILE"); !swarm_file.empty()) {
    qos_file = swarm_file;
    where = "SWARM_QOS_FILE";
  } else if (const std::string fastdds_file = env("FASTRTPS_DEFAULT_PROFILES_FILE"); !fastdds_file.empty()) {
    qos_file = fastdds_file;
    where = "FASTRTPS_DEFAULT_PROFILES_FILE";
  } else {
    qos_file = defaultQosFile();
    where = "the built-in QoS file path";
  }
  if (!std::ifstream(qos_file).good()) {
    throw std::invalid_argument(where + ": cannot read QoS profile file '" + qos_file + "'");
  }
}

void DdsOptions::resolveNetwork(const std::string& interface_flag, const std::string& server_flag,
                                const std::string& peers_flag) {
  const std::string peer_list = peers_flag.empty() ? env("SWARM_PEERS") : peers_flag;
  if (!peer_list.empty()) {
    std::vector<std::string> hosts;
    std::stringstream in(peer_list);
    for (std::string host; std::getline(in, host, ',');) hosts.push_back(host);
    // Containers of one compose file start together: a peer's name resolves once its container runs.
    peers = resolvePeers(hosts, peers_flag.empty() ? "SWARM_PEERS" : "--peers", 60.0);
  }
  if (!interface_flag.empty()) {
    interface_address = interfaceAddress(interface_flag, "--interface");
  } else if (const std::string name = env("SWARM_INTERFACE"); !name.empty()) {
    interface_address = interfaceAddress(name, "SWARM_INTERFACE");
  }
  if (!server_flag.empty()) {
    discovery_server = resolveServer(server_flag, "--discovery-server");
  } else if (const std::string server = env("SWARM_DISCOVERY_SERVER"); !server.empty()) {
    discovery_server = resolveServer(server, "SWARM_DISCOVERY_SERVER");
  }
}

void DdsOptions::resolveSecurity(const std::string& secure_flag) {
  std::string where = "--secure";
  std::string dir = secure_flag;
  if (dir.empty()) {
    dir = env("SWARM_SECURITY_DIR");
    where = "SWARM_SECURITY_DIR";
  }
  if (dir.empty()) return;
  std::error_code ec;
  const auto absolute = std::filesystem::canonical(dir, ec);
  if (ec || !std::filesystem::is_directory(absolute)) {
    throw std::invalid_argument(where + ": '" + dir + "' is not a directory of swarm credentials (make one with "
                                "scripts/swarm certs SCENARIO DIR)");
  }
  security_dir = absolute.string();
}

void DdsFlags::addTo(CLI::App& app) {
  app.add_option("--domain", domain_, "DDS domain id (default: SWARM_DOMAIN or 0)");
  app.add_option("--qos-profile", profile_,
                 "participant QoS profile: localhost, localhost-udp or network (default: SWARM_QOS_PROFILE or " +
                     default_profile_ + ")");
  app.add_option("--qos-file", file_, "Fast DDS XML profile file (default: SWARM_QOS_FILE or the built-in one)");
  app.add_option("--interface", interface_,
                 "separate hosts: UDP (and multicast discovery) only on this interface, by name or IPv4 address "
                 "(default: SWARM_INTERFACE)");
  app.add_option("--discovery-server", server_,
                 "separate hosts without multicast: HOST:PORT of a discovery server (default: "
                 "SWARM_DISCOVERY_SERVER)");
  app.add_option("--peers", peers_,
                 "separate hosts where multicast does not carry: HOST[,HOST...] to announce this participant to "
                 "(default: SWARM_PEERS)");
  app.add_option("--secure", secure_,
                 "DDS Security: authenticate, encrypt and check permissions with the swarm credentials in DIR "
                 "(made by scripts/swarm certs; default: SWARM_SECURITY_DIR)");
}

DdsOptions DdsFlags::finish() const {
  DdsOptions o;
  o.profile = default_profile_;
  o.resolve(domain_, profile_, file_);
  o.resolveNetwork(interface_, server_, peers_);
  o.resolveSecurity(secure_);
  return o;
}

}  // namespace swarm::dds
