// The DDS layer across real processes: keyed samples travel both ways, a late joiner gets the last
// transient-local sample per key, own data arrives only in the agent's partition, and the localhost profile
// keeps every socket on loopback. Each test process uses a domain id of its own.
#include <gtest/gtest.h>

#include <map>

#include <dirent.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/topic/IContentFilter.hpp>

#include "common/core/process.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/shm_ports.hpp"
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
  dds::Reader<Pose> reader(participant, {0, std::nullopt, "", &wakeup, "", ""});  // a tool's: every partition
  dds::Writer<Pose> writer(participant, 1);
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
  EXPECT_EQ(reader.foreign().count(3), 1u);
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
  dds::Writer<Pose> writer(participant, 1);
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

// fastddsgen 2.3 writes and reads a bounded sequence of any length; the layer holds the IDL's bounds: our
// writer refuses a longer sample, and a reader drops one that a writer sent anyway.
TEST(Dds, ASamplePastItsIdlBoundIsRefusedAndDroppedAsMalformed) {
  const dds::DdsOptions options = testOptions();
  dds::Participant participant(options, "test_dds_bounds");
  Wakeup wakeup;
  dds::ReaderOptions ro;
  ro.queue_capacity = 16;
  ro.wakeup = &wakeup;
  ro.partition = "bounds";
  dds::Reader<LidarScan> reader(participant, ro);
  dds::Writer<LidarScan> writer(participant, dds::TopicTraits<LidarScan>::kTopic, "bounds");
  ASSERT_TRUE(wakeup.waitFor([&] { return writer.matchedReaders() >= 1; }, 20s));
  LidarScan within;
  within.agent_id(1);
  within.header().seq(1);
  within.points(std::vector<Point3f>(MAX_SCAN_RAYS));
  // More points than the bound, but no ranges: it fits the type's largest size, so the middleware sends it.
  LidarScan past = within;
  past.header().seq(2);
  past.points(std::vector<Point3f>(MAX_SCAN_RAYS + 1));
  EXPECT_TRUE(writer.write(within));
  EXPECT_FALSE(writer.write(past));
  ASSERT_TRUE(writer.raw()->write(&past));  // what a writer that does not check the bound sends
  LidarScan after = within;
  after.header().seq(3);
  ASSERT_TRUE(writer.write(after));
  ASSERT_TRUE(wakeup.waitFor([&] { return reader.latest(1) && reader.latest(1)->header().seq() == 3; }, 20s));
  std::vector<std::uint64_t> seqs;
  for (const LidarScan& scan : reader.take()) seqs.push_back(scan.header().seq());
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{1, 3}));
  EXPECT_EQ(reader.malformed(), 1u);
}

// A sample larger than the type's largest size (from a writer that declares no bound) is refused by the
// middleware before it is stored: every history is preallocated at that size. Had it been stored, the bound
// check would have counted it as malformed.
TEST(Dds, AnOversizedSampleIsRefusedBeforeItIsStored) {
  const dds::DdsOptions options = testOptions();
  auto peer = startPeer("publish-oversized-path", options);
  expectLine(*peer, "PUBLISHED");
  dds::Participant participant(options, "test_dds_oversized");
  Wakeup wakeup;
  dds::Reader<Path> reader(participant, {64, std::nullopt, "", &wakeup, "", ""});
  ASSERT_TRUE(wakeup.waitFor([&] { return reader.latest(1).has_value(); }, 20s));
  std::this_thread::sleep_for(200ms);
  std::vector<std::uint32_t> versions;
  for (const Path& p : reader.take()) versions.push_back(p.version());
  EXPECT_EQ(versions, (std::vector<std::uint32_t>{2}));
  EXPECT_EQ(reader.malformed(), 0u);
  EXPECT_EQ(peer->stop(), 0);
}

// Every endpoint holds as many instances as the scenario has agents, plus the world's (a tool without a
// scenario: the wire's maximum), each with the profile's history.
TEST(Dds, ResourceLimitsComeFromTheScenariosAgents) {
  const dds::DdsOptions options = testOptions();
  dds::Participant sized(options.forAgents({1, 2, 3}), "test_dds_sized");
  const dds::Reader<Pose> pose_reader(sized);
  const dds::Writer<Path> path_writer(sized, 1);
  const auto r = pose_reader.raw()->get_qos().resource_limits();
  EXPECT_EQ(r.max_instances, 4);
  EXPECT_EQ(r.max_samples_per_instance, 4);  // the profile's keep-last 4
  EXPECT_EQ(r.max_samples, 16 + 256);        // and room for samples waiting for lost ones to be repaired
  EXPECT_EQ(r.allocated_samples, 1);
  const auto w = path_writer.raw()->get_qos().resource_limits();
  EXPECT_EQ(w.max_instances, 4);
  EXPECT_EQ(w.max_samples, 16 + 256);
  dds::Participant tool(options, "test_dds_tool");
  const dds::Reader<Pose> tool_reader(tool);
  EXPECT_EQ(tool_reader.raw()->get_qos().resource_limits().max_instances, static_cast<int>(MAX_AGENTS));
}

// A VOLATILE writer of Fast DDS 2.9.1 keeps, for good, a sample that missed the "acknowledged by all" notice,
// and sends a GAP from it to the newest sample with every heartbeat (deploy/qos/skyswarm_qos.xml): every
// reliable writer profile is transient-local.
TEST(Dds, EveryReliableWriterProfileIsTransientLocal) {
  dds::Participant participant(testOptions(), "test_dds_durability");
  for (const char* profile : {"swarm/clock", "swarm/ground_truth", "swarm/lidar", "swarm/control", "swarm/pose",
                              "swarm/path", "swarm/trajectory", "swarm/status", "swarm/priority", "swarm/collision"}) {
    eprosima::fastdds::dds::DataWriterQos qos;
    ASSERT_EQ(participant.publisher("")->get_datawriter_qos_from_profile(profile, qos), ReturnCode_t::RETCODE_OK)
        << profile;
    EXPECT_EQ(qos.reliability().kind, eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS) << profile;
    EXPECT_EQ(qos.durability().kind, eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS) << profile;
  }
}

// Fast DDS keeps an instance while its writer lives, so a writer of ids beyond the scenario would fill a
// reader sized for 2 agents. The agent id filter refuses them before they are stored, and counts them.
TEST(Dds, IdsBeyondTheScenarioAreRefusedAndCountedAndDoNotStarveTheRealOnes) {
  const dds::DdsOptions options = testOptions();
  dds::Participant participant(options.forAgents({1, 2}), "test_dds_forged_ids");
  Wakeup wakeup;
  dds::Reader<Pose> reader(participant, {1024, std::nullopt, "", &wakeup, "", ""});
  dds::Participant forger_participant(options, "test_dds_forger");
  dds::Writer<Pose> forger(forger_participant, 1);
  dds::Writer<Pose> forger2(forger_participant, 2);
  ASSERT_TRUE(wakeup.waitFor([&] { return forger.matchedReaders() >= 1 && forger2.matchedReaders() >= 1; }, 20s));
  for (std::uint32_t id = 100; id < 140; ++id) forger.write(makePose(id, 1));
  forger.write(makePose(1, 7));
  forger2.write(makePose(2, 7));
  forger.write(makePose(2, 9));  // agent 2's id from agent 1's partition
  ASSERT_TRUE(wakeup.waitFor([&] { return reader.latest(1) && reader.latest(2) && !reader.foreign().empty(); }, 20s))
      << "the real agents' samples never arrived behind " << reader.latestAll().size() << " other keys";
  EXPECT_EQ(reader.latest(1)->header().seq(), 7u);
  EXPECT_EQ(reader.latest(2)->header().seq(), 7u);
  EXPECT_EQ(reader.latestAll().size(), 2u);
  const auto unknown = reader.unknownIds();
  EXPECT_EQ(unknown.size(), 40u);
  EXPECT_EQ(unknown.count(100), 1u);
  EXPECT_EQ(unknown.at(139), 1u);
  EXPECT_EQ(reader.foreign(), (std::map<std::uint32_t, std::uint64_t>{{2, 1}})) << "dropped, counted, by its id";
}

// A watcher that asks for it (ReaderOptions::min_interval_s) gets one sample per agent per interval of
// header.stamp, chosen by the same filter before the sample is decoded or stored; a stamp that goes back (a
// new mission on the domain) starts again.
TEST(Dds, AWatchersReaderTakesOneSamplePerAgentPerIntervalOfItsStamps) {
  const dds::DdsOptions options = testOptions();
  dds::Participant watcher(options, "test_dds_watcher");
  Wakeup wakeup;
  dds::ReaderOptions every_half_second{1024, std::nullopt, dds::kEveryPartition, &wakeup, "", ""};
  every_half_second.min_interval_s = 0.5;
  dds::Reader<Pose> reader(watcher, every_half_second);
  dds::Participant writer_participant(options, "test_dds_poses");
  dds::Writer<Pose> one(writer_participant, 1);
  dds::Writer<Pose> two(writer_participant, 2);
  ASSERT_TRUE(wakeup.waitFor([&] { return one.matchedReaders() >= 1 && two.matchedReaders() >= 1; }, 20s));
  std::uint64_t seq = 0;
  const auto write = [&](dds::Writer<Pose>& w, std::uint32_t id, double stamp) {
    Pose p = makePose(id, ++seq);
    p.header().stamp(stamp);
    ASSERT_TRUE(w.write(p));
    std::this_thread::sleep_for(2ms);
  };
  for (int k = 0; k <= 10; ++k) {
    write(one, 1, 0.1 * k);
    write(two, 2, 0.1 * k);
  }
  write(one, 1, 0.2);  // back in time
  std::map<std::uint32_t, std::vector<double>> stamps;
  const auto taken = [&] {
    for (auto& r : reader.takeReceived()) stamps[r.sample.agent_id()].push_back(r.sample.header().stamp());
    return stamps[1].size() >= 4 && stamps[2].size() >= 3;
  };
  ASSERT_TRUE(wakeup.waitFor(taken, 20s)) << stamps[1].size() << " and " << stamps[2].size() << " samples";
  std::this_thread::sleep_for(200ms);
  taken();
  EXPECT_EQ(stamps[1], (std::vector<double>{0.0, 0.5, 0.1 * 10, 0.2}));
  EXPECT_EQ(stamps[2], (std::vector<double>{0.0, 0.5, 0.1 * 10}));
  EXPECT_TRUE(reader.unknownIds().empty()) << "a decimated sample is not an unknown id";
}

// Every filter runs in its reader's process: another participant's factory (a writer's, which Fast DDS asks
// to filter for the reader when it registered the same class) declines the reader's expression.
TEST(Dds, OnlyTheReadersOwnFactoryMakesItsFilter) {
  dds::AgentFilterFactory reader_side, writer_side;
  const std::string expression = reader_side.expressionFor({1, 2}, std::make_shared<dds::RefusedIds>(), 0.5);
  // The writer's participant has readers of its own, numbered as the reader's are.
  (void)writer_side.expressionFor({1, 2}, std::make_shared<dds::RefusedIds>(), 0.0);
  eprosima::fastdds::dds::IContentFilter* filter = nullptr;
  const eprosima::fastdds::dds::LoanableSequence<const char*> no_parameters;
  EXPECT_EQ(writer_side.create_content_filter(dds::kAgentFilterClass, "swarm::Pose", nullptr, expression.c_str(),
                                              no_parameters, filter),
            ReturnCode_t::RETCODE_BAD_PARAMETER);
  EXPECT_EQ(filter, nullptr);
  ASSERT_EQ(reader_side.create_content_filter(dds::kAgentFilterClass, "swarm::Pose", nullptr, expression.c_str(),
                                              no_parameters, filter),
            ReturnCode_t::RETCODE_OK);
  ASSERT_NE(filter, nullptr);
  reader_side.delete_content_filter(dds::kAgentFilterClass, filter);
}

// The agent id and the stamp, read from a sample's first bytes as it travels (both byte orders).
TEST(Dds, TheAgentIdAndStampAreReadFromTheSerializedSample) {
  Pose p = makePose(7, 3);
  p.header().stamp(12.25);
  dds::TopicTraits<Pose>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&p)());
  ASSERT_TRUE(type.serialize(&p, &payload));
  EXPECT_EQ(dds::serializedAgentId(payload.data, payload.length), std::optional<std::uint32_t>(7));
  EXPECT_EQ(dds::serializedStamp(payload.data, payload.length), std::optional<double>(12.25));
  // The same sample in big-endian CDR.
  std::vector<unsigned char> big = {0x00, 0x00, 0x00, 0x00, 0, 0, 0, 7, 0, 0, 0, 0};
  double stamp = 12.25;
  unsigned char bytes[8];
  std::memcpy(bytes, &stamp, 8);
  for (int i = 7; i >= 0; --i) big.push_back(bytes[i]);
  EXPECT_EQ(dds::serializedAgentId(big.data(), big.size()), std::optional<std::uint32_t>(7));
  EXPECT_EQ(dds::serializedStamp(big.data(), big.size()), std::optional<double>(12.25));
  EXPECT_FALSE(dds::serializedStamp(big.data(), 12).has_value());  // too short
}

// Discovery announces every DataReader to every participant, so a process reads an agent topic with one
// DataReader in every agent's partition, however many agents the scenario has (one per agent's partition made
// discovery of 32 vehicles never end), and still drops a sample whose writer is not in its agent's partition.
TEST(Dds, OneReaderReadsEveryAgentAndChecksTheWritersPartition) {
  const dds::DdsOptions options = testOptions();
  struct PoseReaders : eprosima::fastdds::dds::DomainParticipantListener {
    void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                                 eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
      if (info.status == eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER &&
          info.info.guid().guidPrefix != p->guid().guidPrefix && info.info.topicName() == "swarm/pose") {
        ++count;
      }
    }
    std::atomic<int> count{0};
  } announced;
  dds::Participant writers(options, "test_dds_pose_writers", &announced);
  std::vector<std::uint32_t> ids;
  for (std::uint32_t id = 1; id <= 32; ++id) ids.push_back(id);
  dds::Participant participant(options.forAgents(ids), "test_dds_one_reader");
  Wakeup wakeup;
  dds::ReaderOptions ro;
  ro.queue_capacity = 16;
  ro.wakeup = &wakeup;
  dds::Reader<Pose> reader(participant, ro);
  dds::Writer<Pose> agent7(writers, 7);
  dds::Writer<Pose> agent8(writers, 8);
  ASSERT_TRUE(wakeup.waitFor([&] { return agent7.matchedReaders() >= 1 && agent8.matchedReaders() >= 1; }, 20s));
  agent7.write(makePose(7, 1));
  agent8.write(makePose(9, 1));  // agent 9's id from agent 8's partition
  agent8.write(makePose(8, 2));
  ASSERT_TRUE(wakeup.waitFor([&] { return reader.latest(7) && reader.latest(8) && !reader.foreign().empty(); }, 20s));
  EXPECT_EQ(announced.count.load(), 1) << "DataReaders announced on swarm/pose for 32 agents";
  EXPECT_EQ(reader.matchedWriters(), 2);
  EXPECT_EQ(reader.foreign(), (std::map<std::uint32_t, std::uint64_t>{{9, 1}})) << "dropped, counted, by its id";
  EXPECT_FALSE(reader.latest(9));
  std::set<std::uint32_t> taken;
  for (const Pose& p : reader.take()) taken.insert(p.agent_id());
  EXPECT_EQ(taken, (std::set<std::uint32_t>{7, 8}));
}

std::set<std::string> shmFiles() {
  std::set<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm")) out.insert(e.path().filename().string());
  return out;
}

// `file` is one of the files of a shared-memory port of `domain`.
bool portOfDomain(const std::string& file, int domain) {
  const std::size_t at = file.find("fastrtps_port");
  const int port = at == std::string::npos ? 0 : std::atoi(file.c_str() + at + 13);
  return port >= dds::firstPortOf(domain) && port < dds::firstPortOf(domain) + 250;
}

// What a SIGKILLed participant leaves in /dev/shm (its segment and the port it listened on) is removed; what
// a live one holds stays, this process's own included (common/dds/shm_ports.hpp).
TEST(Dds, AKilledParticipantsSharedMemoryIsRemovedAndALiveOnesStays) {
  const dds::DdsOptions options = testOptions();
  auto participant_ptr = std::make_unique<dds::Participant>(options, "test_dds_shm");
  dds::Participant& participant = *participant_ptr;
  Wakeup wakeup;
  auto reader_ptr =
      std::make_unique<dds::Reader<Pose>>(participant, dds::ReaderOptions{0, std::nullopt, "", &wakeup, "", ""});
  auto writer_ptr = std::make_unique<dds::Writer<Pose>>(participant, 1);
  dds::Reader<Pose>& reader = *reader_ptr;
  dds::Writer<Pose>& writer = *writer_ptr;
  // This participant's files: its domain's ports (nobody else is on it yet) and the segments this process
  // maps. (Not all of /dev/shm: tests running beside this one come and go.)
  std::set<std::string> own;
  for (const std::string& f : shmFiles()) {
    if (portOfDomain(f, options.domain)) own.insert(f);
  }
  {
    std::ifstream maps("/proc/self/maps");
    for (std::string line; std::getline(maps, line);) {
      const std::size_t at = line.find("/dev/shm/fastrtps_");
      if (at == std::string::npos || line.find("port", at) != std::string::npos) continue;
      const std::string segment = line.substr(at + 9, 25);  // "fastrtps_" and 16 hex digits
      own.insert(segment);
      own.insert(segment + "_el");
    }
  }
  ASSERT_FALSE(own.empty());
  auto peer = startPeer("echo", options);
  expectLine(*peer, "READY");
  ASSERT_TRUE(wakeup.waitFor([&] { return writer.matchedReaders() >= 2 && reader.matchedWriters() >= 2; }, 20s));
  for (unsigned long long seq = 1; seq <= 5; ++seq) writer.write(makePose(1, seq));  // traffic both ways
  ASSERT_TRUE(wakeup.waitFor([&] { return reader.latest(101).has_value(); }, 10s));
  std::set<std::string> peers;  // the peer's files (and any a parallel test made meanwhile)
  for (const std::string& f : shmFiles()) {
    if (!own.count(f)) peers.insert(f);
  }
  ASSERT_FALSE(peers.empty()) << "the peer made no shared-memory files: is SHM in the localhost profile?";
  peer->signal(SIGKILL);
  peer->wait(10s);

  // A participant made now (an agent restarted with the dead one's id) does not take over the dead one's
  // port (Fast DDS would remove the file and make a new one, which writers that knew the old one may never
  // notice): the dead port's file stays as it was.
  std::map<std::string, ino_t> dead_ports;
  for (const std::string& f : peers) {
    struct stat st {};
    if (portOfDomain(f, options.domain) && f.find("sem.") == std::string::npos &&
        ::stat(("/dev/shm/" + f).c_str(), &st) == 0) {
      dead_ports[f] = st.st_ino;
    }
  }
  ASSERT_FALSE(dead_ports.empty());
  {
    dds::Participant fresh(options, "test_dds_fresh");
    dds::Reader<Pose> fresh_reader(fresh, {0, std::nullopt, "", &wakeup, "", ""});
    writer.write(makePose(3, 1));
    EXPECT_TRUE(wakeup.waitFor([&] { return fresh_reader.latest(3).has_value(); }, 10s)) << "the fresh one hears";
    for (const auto& [f, inode] : dead_ports) {
      struct stat st {};
      EXPECT_TRUE(::stat(("/dev/shm/" + f).c_str(), &st) == 0 && st.st_ino == inode)
          << "/dev/shm/" << f << " of the dead peer was taken over";
    }
  }

  const dds::ShmRemoved removed = dds::removeOrphanedShm(options.domain);
  EXPECT_GE(removed.segments, 1);
  EXPECT_GE(removed.ports, 1);
  const std::set<std::string> after = shmFiles();
  for (const std::string& f : own) {
    EXPECT_TRUE(after.count(f)) << "/dev/shm/" << f << " of this live participant was removed";
  }
  for (const std::string& f : peers) {  // the peer's ports on this domain are gone
    if (portOfDomain(f, options.domain)) {
      EXPECT_FALSE(after.count(f)) << "/dev/shm/" << f << " stayed";
    }
  }
  // This participant still works: it hears itself.
  writer.write(makePose(2, 1));
  EXPECT_TRUE(wakeup.waitFor([&] { return reader.latest(2).has_value(); }, 10s));
  // Sending to the dead peer made its port again (a writer creates the port it sends to): once this
  // participant is gone too, nothing of the domain stays.
  reader_ptr.reset();
  writer_ptr.reset();
  participant_ptr.reset();
  dds::removeOrphanedShm(options.domain);
  for (const std::string& f : shmFiles())
    EXPECT_FALSE(portOfDomain(f, options.domain)) << "/dev/shm/" << f << " stayed";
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
