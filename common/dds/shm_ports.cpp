#include "common/dds/shm_ports.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <system_error>

namespace swarm::dds {
namespace {

constexpr int kPortsPerDomain = 250;  // Fast DDS's domain id gain

// Whether another process holds a lock on `path` (the listener of a port holds its lock file).
bool lockedByAnotherProcess(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) return false;
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;
  const bool held = ::fcntl(fd, F_GETLK, &lock) == 0 && lock.l_type != F_UNLCK;
  ::close(fd);
  return held;
}

// Whether this process has `path` open (its own listeners' lock files: F_GETLK does not report own locks).
bool openHere(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path target = fs::weakly_canonical(path, ec);
  for (const auto& fd : fs::directory_iterator("/proc/self/fd", ec)) {
    std::error_code link_ec;
    if (fs::read_symlink(fd.path(), link_ec) == target) return true;
  }
  return false;
}

bool held(const std::string& lock_file) {
  std::error_code ec;
  return std::filesystem::exists(lock_file, ec) && (lockedByAnotherProcess(lock_file) || openHere(lock_file));
}

}  // namespace

int firstPortOf(int domain) { return 7400 + kPortsPerDomain * domain; }

int removeOrphanedPorts(int domain, const std::string& dir) {
  namespace fs = std::filesystem;
  int removed = 0;
  for (int port = firstPortOf(domain); port < firstPortOf(domain) + kPortsPerDomain; ++port) {
    const std::string base = dir + "/fastrtps_port" + std::to_string(port);
    std::error_code ec;
    if (!fs::exists(base, ec)) continue;
    if (held(base + "_el") || held(base + "_sl")) continue;
    for (const char* suffix : {"", "_el", "_sl"}) fs::remove(base + suffix, ec);
    fs::remove(dir + "/sem.fastrtps_port" + std::to_string(port) + "_mutex", ec);
    ++removed;
  }
  return removed;
}

}  // namespace swarm::dds
