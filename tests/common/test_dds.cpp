// The DDS layer across real processes: keyed samples travel both ways, a late joiner gets the last
// transient-local sample per key, own data arrives only in the agent's partition, and the localhost profile
// keeps every socket on loopback. Each test process uses a domain id of its own.
#include <gtest/gtest.h>

#include <map>

#include <dirent.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "common/core/process.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;

dds::DdsOptions testOptions() {
  dds::DdsOptions o;
  o.resolve(test::claimDomain(), "localhost", "");
  return o;
}

std::unique_ptr<ChildProcess> startPeer(const std::string& mode, const dds::DdsOptions& o) {
  ChildProcess::Options opts;
  opts.capture_stdout = true;
  auto peer = std::make_unique<ChildProcess>(
      std::vector<std::string>{test::binPath("swarm_test_peer"), mode, "--domain", std::to_string(o.domain),
                               "--qos-profile", o.profile, "--qos-file", o.qos_file, "--seconds", "60"},
      opts);
  return peer;
}

void expectLine(ChildProcess& peer, const std::string& expected) {
  const auto line = peer.readLine(20s);
  ASSERT_TRUE(line.has_value()) << "peer said nothing";
  ASSERT_EQ(*line, expected);
}

Pose makePose(std::uint32_t id, unsigned long long seq) {
  Pose p;
  p.agent_id(id);
  p.header().seq(seq);
  p.header().stamp(0.01 * static_cast<double>(seq));
  p.position().x(id * 10.0 + static_cast<double>(seq));
  p.position().y(-1.0 * id);
  p.position_sigma(0.01 * id);
  return p;
}

TEST(Dds, TwoProcessesExchangeKeyedSamples) {
  const dds::DdsOptions options = testOptions();
  dds::Participant participant(options, "test_dds");
  Wakeup wakeup;
  dds::Reader<Pose> reader(participant, {0, std::nullopt, "", &wakeup, "", ""});
  dds::Writer<Pose> writer(participant);
  auto peer = startPeer("echo", options);
  expectLine(*peer, "READY");
  // Wait for the peer's reader and writer to match ours, both directions.
  ASSERT_TRUE(wakeup.waitFor([&] { return writer.matchedReaders() >= 2 && reader.matchedWriters() >= 2; }, 20s));

  for (unsigned long long seq = 1; seq <= 5; ++seq) {
    for (std::uint32_t id = 1; id <= 3; ++id) writer.write(makePose(id, seq));
  }
  const bool all = wakeup.waitFor(
      [&] {
        for (std::uint32_t id = 101; id <= 103; ++id) {
          const auto p = reader.latest(id);
          if (!p || p->header().seq() != 5) return false;
        }
        return true;
      },
      20s);
  ASSERT_TRUE(all) << "echoes missing";
  for (std::uint32_t id = 1; id <= 3; ++id) {
    Pose expected = makePose(id, 5);
    expected.agent_id(id + 100);
    EXPECT_EQ(*reader.latest(id + 100), expected);
    EXPECT_EQ(*reader.latest(id), makePose(id, 5));  // our own samples, seen through our own reader
  }
  EXPECT_EQ(peer->stop(), 0);
}

TEST(Dds, LateJoinerGetsTheLastTransientLocalSamplePerKey) {
  const dds::DdsOptions options = testOptions();
  auto peer = startPeer("publish-paths", options);
  expectLine(*peer, "PUBLISHED");
  // Join only now, after every sample was written.
  dds::Participant participant(options, "test_dds_late");
  Wakeup wakeup;
  dds::Reader<Path> reader(participant, {64, std::nullopt, "", &wakeup, "", ""});
  const bool all = wakeup.waitFor(
      [&] {
        return reader.latestAll().size() == 3 && reader.latest(1)->version() == 5 && reader.latest(2)->version() == 5 &&
               reader.latest(3)->version() == 5;
      },
      20s);
  ASSERT_TRUE(all) << "have " << reader.latestAll().size() << " keys";
  for (std::uint32_t id = 1; id <= 3; ++id) {
    const Path p = *reader.latest(id);
    EXPECT_EQ(p.priority(), static_cast<int>(id));
    ASSERT_EQ(p.waypoints().size(), 5u);
    EXPECT_EQ(p.waypoints()[4].y(), 4.0);
  }
  // Keep-last-4 per key (a lockstep tick may still need the version before the newest): the late joiner
  // got versions 2..5 of each key, in order, and nothing older.
  std::map<std::uint32_t, std::vector<std::uint32_t>> versions;
  for (const Path& p : reader.take()) versions[p.agent_id()].push_back(p.version());
  for (std::uint32_t id = 1; id <= 3; ++id) EXPECT_EQ(versions[id], (std::vector<std::uint32_t>{2, 3, 4, 5})) << id;
  EXPECT_EQ(peer->stop(), 0);
}

TEST(Dds, OwnDataArrivesOnlyInTheAgentsPartition) {
  const dds::DdsOptions options = testOptions();
  auto peer = startPeer("publish-scans", options);
  expectLine(*peer, "READY");
  dds::Participant participant(options, "test_dds_partition");
  Wakeup wakeup;
  dds::ReaderOptions ro;
  ro.only_key = 2;
  ro.queue_capacity = 64;
  ro.wakeup = &wakeup;
  dds::Reader<LidarScan> reader(participant, ro);
  dds::ReaderOptions all;
  all.partition = dds::kEveryPartition;
  all.wakeup = &wakeup;
  dds::Reader<LidarScan> watcher(participant, all);
  ASSERT_TRUE(wakeup.waitFor([&] { return reader.received() >= 5 && watcher.latestAll().size() == 3; }, 20s));
  const auto own = reader.latestAll();
  ASSERT_EQ(own.size(), 1u);
  EXPECT_EQ(own.begin()->first, 2u);
  const LidarScan scan = own.begin()->second;
  ASSERT_EQ(scan.ranges().size(), 16u * 360u);
  EXPECT_EQ(scan.ranges()[100], 2.0f);
  for (const LidarScan& s : reader.take()) EXPECT_EQ(s.agent_id(), 2u);
  // Agents 1's and 3's partitions never reach the reader; the forged key in agent 2's partition does, and is
  // dropped.
  EXPECT_GT(reader.foreign(), 0u);
  EXPECT_EQ(reader.matchedWriters(), 2) << "agent 2's writer and the forger, nobody else's";
  EXPECT_EQ(watcher.matchedWriters(), 4);
  EXPECT_EQ(peer->stop(), 0);
}

// The local addresses of this process's own IPv4/IPv6 UDP and TCP sockets, from /proc.
std::vector<std::string> ownSocketAddresses(int* inspected) {
  std::set<std::string> inodes;
  if (DIR* d = opendir("/proc/self/fd")) {
    while (dirent* e = readdir(d)) {
      char target[256];
      const std::string link = std::string("/proc/self/fd/") + e->d_name;
      const ssize_t n = readlink(link.c_str(), target, sizeof target - 1);
      if (n <= 0) continue;
      target[n] = '\0';
      const std::string t(target);
      if (t.rfind("socket:[", 0) == 0) inodes.insert(t.substr(8, t.size() - 9));
    }
    closedir(d);
  }
  std::vector<std::string> addresses;
  *inspected = 0;
  for (const char* table : {"/proc/self/net/udp", "/proc/self/net/udp6", "/proc/self/net/tcp", "/proc/self/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::string slot, local, remote, state, queues, timer, retr, uid, timeout, inode;
      row >> slot >> local >> remote >> state >> queues >> timer >> retr >> uid >> timeout >> inode;
      if (!inodes.count(inode)) continue;
      ++*inspected;
      addresses.push_back(std::string(table) + " " + local);
    }
  }
  return addresses;
}

TEST(Dds, LocalhostProfileOpensSocketsOnLoopbackOnly) {
  const dds::DdsOptions options = testOptions();
  dds::Participant participant(options, "test_dds_sockets");
  dds::Writer<Pose> writer(participant);
  dds::Reader<Pose> reader(participant);
  writer.write(makePose(1, 1));
  std::this_thread::sleep_for(300ms);  // let discovery open whatever it opens
  int inspected = 0;
  const auto addresses = ownSocketAddresses(&inspected);
  ASSERT_GT(inspected, 0) << "found no socket of this process: the check would prove nothing";
  for (const std::string& a : addresses) {
    const std::string local = a.substr(a.find(' ') + 1);
    const std::string host = local.substr(0, local.find(':'));
    const bool ipv4_loopback = host == "0100007F";                          // 127.0.0.1
    const bool ipv6_loopback = host == "00000000000000000000000001000000";  // ::1
    EXPECT_TRUE(ipv4_loopback || ipv6_loopback) << "socket bound beyond loopback: " << a;
  }
}

TEST(Dds, UnknownProfileAndUnreadableFilesAreRefused) {
  dds::DdsOptions options = testOptions();
  options.profile = "no-such-profile";
  EXPECT_THROW(dds::Participant(options, "x"), std::invalid_argument);  // bad input: exit 2
  dds::DdsOptions o2;
  EXPECT_THROW(o2.resolve(std::nullopt, "", "/nonexistent/qos.xml"), std::invalid_argument);
  EXPECT_THROW(o2.resolve(233, "", ""), std::invalid_argument);
  ::setenv("SWARM_DOMAIN", "seven", 1);
  EXPECT_THROW(o2.resolve(std::nullopt, "", ""), std::invalid_argument);
  ::setenv("SWARM_DOMAIN", "17", 1);
  o2.resolve(std::nullopt, "", "");
  EXPECT_EQ(o2.domain, 17);
  ::unsetenv("SWARM_DOMAIN");
}

}  // namespace
}  // namespace swarm
