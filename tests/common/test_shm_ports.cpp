// removeOrphanedPorts on a scratch directory: only the domain's ports that no live listener holds go.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/dds/shm_ports.hpp"

namespace fs = std::filesystem;

namespace {

void touch(const fs::path& p) { std::ofstream(p) << "x"; }

struct Scratch {
  fs::path dir;
  Scratch() {
    char tmpl[] = "/tmp/skyswarm-shm-XXXXXX";
    dir = ::mkdtemp(tmpl);
  }
  ~Scratch() { fs::remove_all(dir); }
  fs::path port(int n, const std::string& suffix = "") const {
    return dir / ("fastrtps_port" + std::to_string(n) + suffix);
  }
  fs::path mutex(int n) const { return dir / ("sem.fastrtps_port" + std::to_string(n) + "_mutex"); }
};

TEST(ShmPorts, DomainPortRange) {
  EXPECT_EQ(swarm::dds::firstPortOf(0), 7400);
  EXPECT_EQ(swarm::dds::firstPortOf(106), 33900);
}

TEST(ShmPorts, RemovesOnlyTheDomainsUnheldPorts) {
  Scratch s;
  const int first = swarm::dds::firstPortOf(3);  // 8150
  // An orphan (a dead sender's port: no lock file), a dead listener's port (lock file nobody holds), a live
  // listener's port (its lock held by another process), and another domain's orphan.
  for (int n : {first + 11, first + 13, first + 15}) {
    touch(s.port(n));
    touch(s.mutex(n));
  }
  touch(s.port(first + 13, "_el"));
  touch(s.port(first + 15, "_el"));
  touch(s.port(first + 250 + 11));

  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t holder = ::fork();
  ASSERT_GE(holder, 0);
  if (holder == 0) {
    const int fd = ::open(s.port(first + 15, "_el").c_str(), O_RDWR);
    struct flock lock {};
    lock.l_type = F_WRLCK;
    lock.l_whence = SEEK_SET;
    const bool ok = fd >= 0 && ::fcntl(fd, F_SETLK, &lock) == 0;
    const char c = ok ? '1' : '0';
    (void)!::write(ready[1], &c, 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ASSERT_EQ(c, '1') << "the holder could not lock";

  // And a listener in this very process (a test's own participant).
  touch(s.port(first + 17));
  touch(s.port(first + 17, "_el"));
  const int own = ::open(s.port(first + 17, "_el").c_str(), O_RDWR);
  ASSERT_GE(own, 0);

  EXPECT_EQ(swarm::dds::removeOrphanedPorts(3, s.dir.string()), 2);
  EXPECT_TRUE(fs::exists(s.port(first + 17))) << "this process's own port stays";
  ::close(own);
  ::kill(holder, SIGKILL);
  ::waitpid(holder, nullptr, 0);
  ::close(ready[0]);
  ::close(ready[1]);

  EXPECT_FALSE(fs::exists(s.port(first + 11)));
  EXPECT_FALSE(fs::exists(s.mutex(first + 11)));
  EXPECT_FALSE(fs::exists(s.port(first + 13)));
  EXPECT_FALSE(fs::exists(s.port(first + 13, "_el")));
  EXPECT_TRUE(fs::exists(s.port(first + 15))) << "a live listener's port stays";
  EXPECT_TRUE(fs::exists(s.port(first + 15, "_el")));
  EXPECT_TRUE(fs::exists(s.mutex(first + 15)));
  EXPECT_TRUE(fs::exists(s.port(first + 250 + 11))) << "another domain's port stays";
  // Now that their holders have let go, the last two ports are orphans too.
  EXPECT_EQ(swarm::dds::removeOrphanedPorts(3, s.dir.string()), 2);
}

}  // namespace
