#include "common/dds/shm_ports.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <system_error>
#include <vector>

namespace swarm::dds {
namespace {

constexpr int kPortsPerDomain = 250;  // Fast DDS's domain id gain

// Whether a live process (this one included: flock(2) locks belong to an open file, not to a process) holds
// a lock on `lock_file`, the way Fast DDS itself tests it (RobustExclusiveLock::is_locked): try to take it.
bool held(const std::string& lock_file) {
  const int fd = ::open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  if (!locked) ::flock(fd, LOCK_UN);
  ::close(fd);
  return locked;
}

// `name` is a participant's segment: "fastrtps_" and 16 hexadecimal digits.
bool isSegment(const std::string& name) {
  const std::string prefix = "fastrtps_";
  if (name.size() != prefix.size() + 16 || name.rfind(prefix, 0) != 0) return false;
  for (std::size_t i = prefix.size(); i < name.size(); ++i) {
    if (!std::isxdigit(static_cast<unsigned char>(name[i]))) return false;
  }
  return true;
}

// Whether a UDP socket can be bound to `port` on every address (nothing listens on it on any interface).
bool udpPortFree(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool free = ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  ::close(fd);
  return free;
}

}  // namespace

int firstPortOf(int domain) { return 7400 + kPortsPerDomain * domain; }

ShmRemoved removeOrphanedShm(int domain, const std::string& dir) {
  namespace fs = std::filesystem;
  ShmRemoved removed;
  std::error_code ec;
  for (int port = firstPortOf(domain); port < firstPortOf(domain) + kPortsPerDomain; ++port) {
    const std::string base = dir + "/fastrtps_port" + std::to_string(port);
    if (!fs::exists(base, ec)) continue;
    if (held(base + "_el") || held(base + "_sl")) continue;
    for (const char* suffix : {"", "_el", "_sl"}) fs::remove(base + suffix, ec);
    fs::remove(dir + "/sem.fastrtps_port" + std::to_string(port) + "_mutex", ec);
    ++removed.ports;
  }
  std::vector<std::string> segments;  // listed first: nothing is removed from a directory being read
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (isSegment(entry.path().filename().string())) segments.push_back(entry.path().string());
  }
  for (const std::string& segment : segments) {
    const std::string lock = segment + "_el";
    // Without its lock file the segment is not one whose owner can be told (the lock comes first): leave it.
    if (!fs::exists(lock, ec) || held(lock)) continue;
    fs::remove(segment, ec);
    fs::remove(lock, ec);
    ++removed.segments;
  }
  return removed;
}

std::optional<int> unusedParticipantId(int domain, int max_ids, const std::string& dir) {
  std::error_code ec;
  for (int id = 0; id < max_ids; ++id) {
    const int metatraffic = firstPortOf(domain) + 10 + 2 * id, user = metatraffic + 1;  // Fast DDS's offsets
    if (user >= firstPortOf(domain) + kPortsPerDomain) break;
    if (std::filesystem::exists(dir + "/fastrtps_port" + std::to_string(user), ec)) continue;
    if (udpPortFree(metatraffic) && udpPortFree(user)) return id;
  }
  return std::nullopt;
}

}  // namespace swarm::dds
