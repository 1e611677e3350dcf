#include "tests/support/test_domain.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <stdexcept>

namespace swarm::test {

int claimDomain() {
  static int claimed = -1;
  if (claimed >= 0) return claimed;
  const int start = static_cast<int>(getpid() % 100);
  for (int i = 0; i < 100; ++i) {
    const int domain = 100 + (start + i) % 100;
    const std::string path = "/tmp/skyswarm-test-domain-" + std::to_string(domain) + ".lock";
    const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      claimed = domain;  // fd stays open: the lock is released when the process exits
      return claimed;
    }
    close(fd);
  }
  throw std::runtime_error("no free DDS test domain in [100, 199]");
}

std::string dataPath(const std::string& relative) { return std::string(SKYSWARM_TEST_DATA_DIR) + "/" + relative; }

std::string binPath(const std::string& name) { return std::string(SKYSWARM_BIN_DIR) + "/" + name; }

}  // namespace swarm::test
