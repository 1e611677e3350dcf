// removeOrphanedShm on a scratch directory: only the domain's ports that no live listener holds, and the
// segments whose lock nobody holds, go.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "common/dds/shm_ports.hpp"
#include "tests/support/test_domain.hpp"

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

// A child that holds flock(2) locks on `files` the way Fast DDS's listeners and participants do, until killed.
pid_t holdLocks(const std::vector<fs::path>& files, int how) {
  int ready[2];
  if (::pipe(ready) != 0) return -1;
  const pid_t holder = ::fork();
  if (holder == 0) {
    bool ok = true;
    for (const fs::path& f : files) {
      const int fd = ::open(f.c_str(), O_RDONLY);
      ok = ok && fd >= 0 && ::flock(fd, how | LOCK_NB) == 0;
    }
    const char c = ok ? '1' : '0';
    (void)!::write(ready[1], &c, 1);
    ::pause();
    ::_exit(0);
  }
  char c = 0;
  const bool ok = holder > 0 && ::read(ready[0], &c, 1) == 1 && c == '1';
  ::close(ready[0]);
  ::close(ready[1]);
  return ok ? holder : -1;
}

void release(pid_t holder) {
  ::kill(holder, SIGKILL);
  ::waitpid(holder, nullptr, 0);
}

TEST(ShmPorts, RemovesOnlyTheDomainsUnheldPortsAndTheDeadSegments) {
  Scratch s;
  const int first = swarm::dds::firstPortOf(3);  // 8150
  // An orphan (a dead sender's port: no lock file), a dead listener's port (lock file nobody holds), live
  // listeners' ports (an exclusive and a shared lock held by another process), and another domain's orphan.
  for (int n : {first + 11, first + 13, first + 15, first + 16}) {
    touch(s.port(n));
    touch(s.mutex(n));
  }
  touch(s.port(first + 13, "_el"));
  touch(s.port(first + 15, "_el"));
  touch(s.port(first + 16, "_sl"));
  touch(s.port(first + 250 + 11));
  // Segments: a dead participant's (lock nobody holds), a live one's, one without a lock file, and a name
  // that is not a segment's.
  const fs::path dead = s.dir / "fastrtps_0123456789abcdef", live = s.dir / "fastrtps_fedcba9876543210",
                 lockless = s.dir / "fastrtps_00000000000000aa", other = s.dir / "fastrtps_notasegment";
  for (const fs::path& f : {dead, live, lockless, other}) touch(f);
  touch(dead.string() + "_el");
  touch(live.string() + "_el");
  touch(other.string() + "_el");

  const pid_t exclusive = holdLocks({s.port(first + 15, "_el"), live.string() + "_el"}, LOCK_EX);
  ASSERT_GT(exclusive, 0) << "the holder could not lock";
  const pid_t shared = holdLocks({s.port(first + 16, "_sl")}, LOCK_SH);
  ASSERT_GT(shared, 0) << "the holder could not lock";
  // And a listener in this very process (a test's own participant).
  touch(s.port(first + 17));
  touch(s.port(first + 17, "_el"));
  const int own = ::open(s.port(first + 17, "_el").c_str(), O_RDONLY);
  ASSERT_GE(own, 0);
  ASSERT_EQ(::flock(own, LOCK_EX | LOCK_NB), 0);

  const swarm::dds::ShmRemoved removed = swarm::dds::removeOrphanedShm(3, s.dir.string());
  EXPECT_EQ(removed.ports, 2);
  EXPECT_EQ(removed.segments, 1);
  EXPECT_FALSE(fs::exists(s.port(first + 11)));
  EXPECT_FALSE(fs::exists(s.mutex(first + 11)));
  EXPECT_FALSE(fs::exists(s.port(first + 13)));
  EXPECT_FALSE(fs::exists(s.port(first + 13, "_el")));
  EXPECT_TRUE(fs::exists(s.port(first + 15))) << "a live exclusive listener's port stays";
  EXPECT_TRUE(fs::exists(s.port(first + 15, "_el")));
  EXPECT_TRUE(fs::exists(s.mutex(first + 15)));
  EXPECT_TRUE(fs::exists(s.port(first + 16))) << "a live shared listener's port stays";
  EXPECT_TRUE(fs::exists(s.port(first + 17))) << "this process's own port stays";
  EXPECT_TRUE(fs::exists(s.port(first + 250 + 11))) << "another domain's port stays";
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_FALSE(fs::exists(dead.string() + "_el"));
  EXPECT_TRUE(fs::exists(live)) << "a live participant's segment stays";
  EXPECT_TRUE(fs::exists(lockless));
  EXPECT_TRUE(fs::exists(other));

  // Once their holders have let go, the last three ports and the live segment are orphans too.
  ::close(own);
  release(exclusive);
  release(shared);
  const swarm::dds::ShmRemoved again = swarm::dds::removeOrphanedShm(3, s.dir.string());
  EXPECT_EQ(again.ports, 3);
  EXPECT_EQ(again.segments, 1);
  EXPECT_FALSE(fs::exists(live));
}

// A participant id is unused while no shared-memory port file of its user port exists and its two UDP
// ports are free.
TEST(ShmPorts, AnUnusedParticipantIdHasNoPortFileAndFreeUdpPorts) {
  Scratch s;
  const int domain = swarm::test::claimDomain();
  const int first = swarm::dds::firstPortOf(domain);
  ASSERT_EQ(swarm::dds::unusedParticipantId(domain, 120, s.dir.string()), 0);
  touch(s.port(first + 11));  // id 0: a dead listener's port (or one a writer made again)
  touch(s.port(first + 15));  // id 2
  EXPECT_EQ(swarm::dds::unusedParticipantId(domain, 120, s.dir.string()), 1);
  // id 1's metatraffic UDP port is taken by someone.
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<std::uint16_t>(first + 12));
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  EXPECT_EQ(swarm::dds::unusedParticipantId(domain, 120, s.dir.string()), 3);
  EXPECT_EQ(swarm::dds::unusedParticipantId(domain, 3, s.dir.string()), std::nullopt) << "ids 0-2 are all used";
  ::close(fd);
}

}  // namespace
