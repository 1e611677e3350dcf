// DDS Security (common/dds/security.hpp) with the credentials scripts/make-certs makes: a participant without
// credentials hears and changes nothing, an agent's credentials write only in its own partition, bad
// credentials are refused before Fast DDS sees them, with the file and the reason, and a secure mission flies
// exactly as the plain one.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>

#include <csignal>
#include <cstdio>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "common/core/process.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/security.hpp"
#include "common/dds/writer.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::vector<std::uint32_t> kAgents = {1, 2, 3};  // open_3.yaml's
const std::string kScenario = test::dataPath("scenarios/open_3.yaml");

std::string makeCerts(const std::string& dir, const std::vector<std::string>& args) {
  std::vector<std::string> cmd = {"bash", std::string(SKYSWARM_SOURCE_DIR) + "/scripts/make-certs"};
  cmd.insert(cmd.end(), args.begin(), args.end());
  std::string output;
  EXPECT_EQ(test::runCommand(cmd, &output, 120.0), 0) << output;
  return dir;
}

// One swarm's credentials for agents 1..3, made once for the test process.
const std::string& swarmCerts() {
  static const std::string dir = [] {
    const std::string d = test::makeTempDir("certs") + "/swarm";
    return makeCerts(d, {d, "1", "2", "3"});
  }();
  return dir;
}

// A copy of them to spoil.
std::string copyOfCerts() {
  const std::string copy = test::makeTempDir("certs-copy") + "/swarm";
  fs::copy(swarmCerts(), copy, fs::copy_options::recursive);
  return copy;
}

dds::DdsOptions plainOptions(int domain) {
  dds::DdsOptions o;
  o.resolve(domain, "localhost", "");
  return o.forAgents(kAgents);
}

dds::DdsOptions secureOptions(int domain, const std::string& identity, const std::string& dir = swarmCerts()) {
  dds::DdsOptions o = plainOptions(domain);
  o.resolveSecurity(dir);
  return o.as(identity);
}

Pose makePose(std::uint32_t id, unsigned long long seq) {
  Pose p;
  p.agent_id(id);
  p.header().seq(seq);
  p.orientation().w(1.0);
  return p;
}

constexpr unsigned long long kForged = 1ull << 40;  // the intruder's first sequence number

// Polls `ready` until it holds or `timeout` passes (matching rings no Wakeup).
template <class Pred>
bool eventually(Pred ready, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!ready()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

// The first line of `process`'s output that starts with `start` (its participant's log lines come before);
// nullopt when none within `timeout`.
std::optional<std::string> lineStartingWith(ChildProcess& process, const std::string& start,
                                            std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    const std::optional<std::string> line = process.readLine(left);
    if (!line) return std::nullopt;
    if (line->rfind(start, 0) == 0) return line;
  }
}

// A participant without credentials in a process of its own (tests/common/dds_peer.cpp, inject: forged clocks,
// poses, plans and commands every 5 ms, for `seconds`). `qos_file`: a copy of the QoS file whose localhost
// profile sets DDS Security's properties itself (a rogue's, below).
std::unique_ptr<ChildProcess> startIntruder(int domain, double seconds, const std::string& qos_file = "") {
  ChildProcess::Options o;
  o.capture_stdout = true;
  std::vector<std::string> cmd = {test::binPath("swarm_test_peer"),
                                  "inject",
                                  "--domain",
                                  std::to_string(domain),
                                  "--qos-profile",
                                  "localhost",
                                  "--seconds",
                                  std::to_string(seconds)};
  if (!qos_file.empty()) cmd.insert(cmd.end(), {"--qos-file", qos_file});
  auto peer = std::make_unique<ChildProcess>(cmd, o);
  EXPECT_TRUE(lineStartingWith(*peer, "READY", 20s)) << "the intruder did not start";
  return peer;
}

// What the intruder heard of the others:
// "HEARD <participants> <endpoints> <samples> WROTE <rounds> WRITERS <writers>".
struct Heard {
  int participants = -1, endpoints = -1, samples = -1, rounds = -1, writers = -1;
};
Heard finish(ChildProcess& intruder, std::chrono::seconds timeout) {
  Heard h;
  const std::string line = lineStartingWith(intruder, "HEARD", timeout).value_or("");
  std::sscanf(line.c_str(), "HEARD %d %d %d WROTE %d WRITERS %d", &h.participants, &h.endpoints, &h.samples, &h.rounds,
              &h.writers);
  EXPECT_EQ(intruder.wait(10s), 0) << line;
  return h;
}

// A secure swarm in this process: the world writes clocks, agent 1 writes poses and reads clocks, agent 2
// reads poses, an observer with the world's credentials reads commands and paths.
struct SecureSwarm {
  static dds::ReaderOptions queued(Wakeup* wakeup) {
    dds::ReaderOptions o;
    o.queue_capacity = 4096;
    o.wakeup = wakeup;
    return o;
  }
  explicit SecureSwarm(int domain)
      : world(secureOptions(domain, dds::kWorldIdentity), "secure-world"),
        clock_w(world),
        agent1(secureOptions(domain, dds::agentIdentity(1)), "secure-agent-1"),
        pose_w(agent1, 1),
        clock_r(agent1, queued(&wakeup)),
        agent2(secureOptions(domain, dds::agentIdentity(2)), "secure-agent-2"),
        pose_r(agent2, queued(&wakeup)),
        observer(secureOptions(domain, dds::kWorldIdentity), "secure-observer"),
        commands(observer, queued(&wakeup)),
        paths(observer, queued(&wakeup)) {}

  bool matched() {
    return eventually([&] { return pose_r.matchedWriters() >= 1 && clock_r.matchedWriters() >= 1; }, 30s);
  }
  // Clocks and poses every 20 ms for `duration`, noting the most endpoints its readers and writers matched.
  void talk(std::chrono::seconds duration) {
    const auto end = std::chrono::steady_clock::now() + duration;
    for (unsigned long long seq = 1; std::chrono::steady_clock::now() < end; ++seq) {
      Clock c;
      c.header().seq(seq);
      c.tick(seq);
      clock_w.write(c);
      pose_w.write(makePose(1, seq));
      most = {std::max(most.pose_writers, pose_r.matchedWriters()),
              std::max(most.clock_writers, clock_r.matchedWriters()),
              std::max(most.command_writers, commands.matchedWriters()),
              std::max(most.path_writers, paths.matchedWriters()),
              std::max(most.clock_readers, clock_w.matchedReaders()),
              std::max(most.pose_readers, pose_w.matchedReaders())};
      std::this_thread::sleep_for(20ms);
    }
  }
  // It heard itself, and only itself: no endpoint of anyone else's matched while it talked, no sample of
  // theirs taken.
  void expectHeardOnlyItself() {
    EXPECT_EQ(most.pose_writers, 1);
    EXPECT_EQ(most.clock_writers, 1);
    EXPECT_EQ(most.command_writers, 0);
    EXPECT_EQ(most.path_writers, 0);
    EXPECT_EQ(most.clock_readers, 1);
    EXPECT_EQ(most.pose_readers, 1);
    for (const Clock& c : clock_r.take()) EXPECT_LT(c.header().seq(), kForged) << "a forged clock was accepted";
    for (const Pose& p : pose_r.take()) EXPECT_LT(p.header().seq(), kForged) << "a forged pose was accepted";
    EXPECT_EQ(commands.received(), 0u);
    EXPECT_EQ(paths.received(), 0u);
  }

  struct Matched {
    int pose_writers = 0, clock_writers = 0, command_writers = 0, path_writers = 0, clock_readers = 0, pose_readers = 0;
  };
  Matched most;
  Wakeup wakeup;
  dds::Participant world;
  dds::Writer<Clock> clock_w;
  dds::Participant agent1;
  dds::Writer<Pose> pose_w;
  dds::Reader<Clock> clock_r;
  dds::Participant agent2;
  dds::Reader<Pose> pose_r;
  dds::Participant observer;
  dds::Reader<ControlCommand> commands;
  dds::Reader<Path> paths;
};

TEST(Security, AParticipantWithoutCredentialsDiscoversReadsAndInjectsNothing) {
  const int domain = test::claimDomain();
  {  // The intruder does hear a plain swarm (so that the counts below prove something).
    dds::Participant plain(plainOptions(domain).as(dds::kWorldIdentity), "plain-world");
    dds::Writer<Clock> clock_w(plain);
    auto intruder = startIntruder(domain, 2.0);
    for (unsigned long long seq = 1; intruder->poll() == std::nullopt && seq < 1000; ++seq) {
      Clock c;
      c.header().seq(seq);
      clock_w.write(c);
      std::this_thread::sleep_for(20ms);
    }
    const Heard heard = finish(*intruder, 10s);
    EXPECT_GT(heard.endpoints, 0);
    EXPECT_GT(heard.samples, 0);
  }
  SecureSwarm swarm(domain);
  ASSERT_TRUE(swarm.matched()) << "the secure participants never matched";
  auto intruder = startIntruder(domain, 4.0);
  swarm.talk(5s);
  const Heard heard = finish(*intruder, 10s);
  // The intruder ran, and found nobody and read nothing.
  EXPECT_GT(heard.rounds, 100);
  // (It does see that participants exist: DDS Security leaves their announcements (SPDP) in the clear, as
  // the authentication handshake needs them. Nothing after that: no topic, no endpoint, no sample.)
  EXPECT_EQ(heard.endpoints, 0) << "participants seen: " << heard.participants;
  EXPECT_EQ(heard.samples, 0);
  swarm.expectHeardOnlyItself();
}

// --- Participants that skip their own checks ---------------------------------------------------------------
// A rogue sets DDS Security's properties in its QoS file itself: nothing of the project's (checkCredentials,
// the permissions a process asks for) stands between its files and Fast DDS, and its own plugins accept what
// it made. Whatever refuses it is the others'.

// Another CA's swarm, with an agent 2 of its own (the same subject name as the swarm's agent 2).
const std::string& foreignCerts() {
  static const std::string dir = [] {
    const std::string d = test::makeTempDir("certs-foreign") + "/other";
    return makeCerts(d, {d, "2"});
  }();
  return dir;
}

struct Rogue {
  std::string name;
  dds::Credentials credentials;
  bool access_control = true;  // false: no dds.sec.access.* property, so no access control plugin
  int writers = 0;             // of inject's four writers, those its own access control lets it create
};

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  ASSERT_TRUE(fs::file_size(path) == text.size()) << path;
}

// The QoS file with `rogue`'s security properties in its localhost profile, in `dir`.
std::string rogueQosFile(const Rogue& rogue, const std::string& dir) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  dds::applySecurity(rogue.credentials, qos);
  std::string properties;
  for (const auto& p : qos.properties().properties()) {
    if (p.name().rfind("dds.sec.", 0) != 0) continue;  // (the default QoS's own properties are in the profile)
    if (!rogue.access_control && p.name().rfind("dds.sec.access.", 0) == 0) continue;
    properties += "          <property><name>" + p.name() + "</name><value>" + p.value() + "</value></property>\n";
  }
  std::string xml = test::slurp(plainOptions(0).qos_file);
  const std::string anchor = "<participant profile_name=\"localhost\">\n      <rtps>\n";
  const auto at = xml.find(anchor);
  EXPECT_NE(at, std::string::npos) << "no localhost profile in " << plainOptions(0).qos_file;
  if (at == std::string::npos) return "";
  xml.insert(at + anchor.size(),
             "        <propertiesPolicy><properties>\n" + properties + "        </properties></propertiesPolicy>\n");
  const std::string file = dir + "/" + rogue.name + ".xml";
  writeFile(file, xml);
  return file;
}

// Agent 2's permissions widened to publish in every agent's partition, signed by the permissions CA of the
// make-certs directory `signer`.
std::string widenedPermissions(const std::string& swarm, const std::string& signer, const std::string& dir) {
  std::string xml = test::slurp(swarm + "/agent-2/permissions.xml");
  const std::string own = "<partition>agent-2</partition>";
  for (auto at = xml.find(own); at != std::string::npos; at = xml.find(own, at)) {
    xml.replace(at, own.size(), "<partition>agent-*</partition>");
  }
  writeFile(dir + "/widened.xml", xml);
  std::string output;
  EXPECT_EQ(test::runCommand(
                {"openssl", "smime", "-sign", "-text", "-in", dir + "/widened.xml", "-out", dir + "/widened.smime",
                 "-signer", signer + "/permissions-ca.pem", "-inkey", signer + "/.ca/permissions-ca.key"},
                &output, 60.0),
            0)
      << output;
  return dir + "/widened.smime";
}

// Three rogues of the swarm in `swarm`, each with its QoS file in `qos_file`. With `repaired`, each has its
// one fault put right: then the others do hear it (the control: what refuses a rogue is its fault).
std::vector<Rogue> rogues(const std::string& swarm, bool repaired, std::vector<std::string>* qos_files) {
  const std::string dir = test::makeTempDir(repaired ? "rogues-repaired" : "rogues");
  const std::string& other = foreignCerts();
  const dds::Credentials genuine = dds::credentialsIn(swarm, dds::agentIdentity(2));
  // Agent 2's identity issued by another CA. It trusts both CAs, so that it accepts the others itself.
  Rogue foreign{"foreign-ca", genuine, true, 2};
  foreign.credentials.ca = dir + "/both-cas.pem";
  writeFile(foreign.credentials.ca, test::slurp(other + "/ca.pem") + test::slurp(swarm + "/ca.pem"));
  if (!repaired) {
    foreign.credentials.certificate = other + "/agent-2/identity.pem";
    foreign.credentials.key = other + "/agent-2/key.pem";
  }
  // Agent 2 with permissions to write in every agent's partition, signed by another CA's permissions CA,
  // which it trusts (with a governance of that CA's signing).
  const std::string& signer = repaired ? swarm : other;
  Rogue widened{"permissions-of-another-ca", genuine, true, 3};
  widened.credentials.permissions_ca = signer + "/permissions-ca.pem";
  widened.credentials.governance = signer + "/governance.smime";
  widened.credentials.permissions = widenedPermissions(swarm, signer, dir);
  // Agent 2 with its own access control off: it writes commands into agent 1's partition, and clocks.
  Rogue unchecked{"no-access-control", genuine, repaired, repaired ? 2 : 4};
  std::vector<Rogue> all = {foreign, widened, unchecked};
  for (const Rogue& r : all) qos_files->push_back(rogueQosFile(r, dir));
  return all;
}

// Each rogue writes for `seconds`, the swarm talks meanwhile; what each heard, by name.
std::vector<std::pair<Rogue, Heard>> runRogues(SecureSwarm& swarm, int domain, bool repaired) {
  std::vector<std::string> qos_files;
  const std::vector<Rogue> cast = rogues(swarmCerts(), repaired, &qos_files);
  std::vector<std::unique_ptr<ChildProcess>> running;
  for (const std::string& file : qos_files) running.push_back(startIntruder(domain, 6.0, file));
  swarm.talk(7s);
  std::vector<std::pair<Rogue, Heard>> heard;
  for (std::size_t i = 0; i < cast.size(); ++i) heard.emplace_back(cast[i], finish(*running[i], 10s));
  return heard;
}

// A participant that skips its own checks is refused by every other: none of its endpoints matched, none
// of its samples taken, and it hears nothing (though its own plugins let it create its writers).
TEST(Security, ParticipantsThatSkipTheirOwnChecksAreRefusedByEveryOther) {
  const int domain = test::claimDomain();
  SecureSwarm swarm(domain);
  ASSERT_TRUE(swarm.matched()) << "the secure participants never matched";
  for (const auto& [rogue, heard] : runRogues(swarm, domain, false)) {
    SCOPED_TRACE(rogue.name);
    EXPECT_EQ(heard.writers, rogue.writers);
    EXPECT_GT(heard.rounds, 100);
    EXPECT_EQ(heard.endpoints, 0) << "participants seen: " << heard.participants;
    EXPECT_EQ(heard.samples, 0);
  }
  swarm.expectHeardOnlyItself();
}

// The control of the test above: the same rogues, each with its fault put right, are matched and hear.
TEST(Security, TheSameRoguesWithTheirFaultPutRightAreHeard) {
  const int domain = test::claimDomain();
  SecureSwarm swarm(domain);
  ASSERT_TRUE(swarm.matched()) << "the secure participants never matched";
  for (const auto& [rogue, heard] : runRogues(swarm, domain, true)) {
    SCOPED_TRACE(rogue.name);
    EXPECT_EQ(heard.writers, rogue.writers);
    EXPECT_GT(heard.endpoints, 0);
    EXPECT_GT(heard.samples, 0);
  }
  EXPECT_EQ(swarm.most.pose_writers, 1 + 3) << "agent 1's and each rogue's, in agent 2's partition";
  EXPECT_EQ(swarm.most.command_writers, 1) << "the rogue without access control's, in agent 1's partition";
}

TEST(Security, AgentTwosCredentialsCannotPublishAsAgentThree) {
  const int domain = test::claimDomain();
  dds::Participant agent2(secureOptions(domain, dds::agentIdentity(2)), "secure-agent-2");
  // Its permissions: its own partition only, none of the world's topics, its own data only.
  try {
    dds::Writer<Pose> as_three(agent2, 3);
    ADD_FAILURE() << "agent 2 got a writer in agent 3's partition";
  } catch (const dds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("permissions"), std::string::npos) << e.what();
  }
  EXPECT_THROW(dds::Writer<Clock>{agent2}, dds::DdsError);
  EXPECT_THROW(dds::Writer<ControlCommand>(agent2, 3), dds::DdsError);
  dds::ReaderOptions theirs;
  theirs.only_key = 3;
  EXPECT_THROW(dds::Reader<GroundTruth>(agent2, theirs), dds::DdsError);

  // In its own partition, agent 3's id is dropped (and counted) by every reader: the partition is the writer's.
  Wakeup wakeup;
  dds::Participant agent1(secureOptions(domain, dds::agentIdentity(1)), "secure-agent-1");
  dds::Reader<Pose> poses(agent1, {0, std::nullopt, "", &wakeup, "", ""});
  dds::Writer<Pose> own(agent2, 2);
  ASSERT_TRUE(eventually([&] { return own.matchedReaders() >= 1; }, 30s));
  for (unsigned long long seq = 1; seq <= 20; ++seq) {
    own.write(makePose(3, seq));
    own.write(makePose(2, seq));
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(wakeup.waitFor([&] { return poses.latest(2) && poses.latest(2)->header().seq() == 20; }, 10s));
  EXPECT_FALSE(poses.latest(3).has_value());
  EXPECT_EQ(poses.foreign().count(3), 1u);
  EXPECT_GT(poses.foreign()[3], 0u);
}

// The world description (swarm/world) and every vehicle's ground truth (swarm/fleet) are the truth the agents
// must not have: no agent's permissions list them, so an agent cannot even make a reader of them; the world
// writes them and the watchers read them (the spy's identity, which swarm-view uses, and the launcher's).
TEST(Security, NoAgentMayReadTheWatchersTruthButTheWorldWritesItAndTheWatchersReadIt) {
  const int domain = test::claimDomain();
  dds::Participant agent(secureOptions(domain, dds::agentIdentity(2)), "secure-agent-2");
  try {
    dds::Reader<WorldDescription> peek(agent);
    ADD_FAILURE() << "agent 2 got a reader of swarm/world";
  } catch (const dds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("permissions"), std::string::npos) << e.what();
  }
  try {
    dds::Reader<FleetTruth> peek(agent);
    ADD_FAILURE() << "agent 2 got a reader of swarm/fleet";
  } catch (const dds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("permissions"), std::string::npos) << e.what();
  }
  dds::Participant world(secureOptions(domain, dds::kWorldIdentity), "swarm-world");
  dds::Writer<WorldDescription> writer(world);
  dds::Writer<FleetTruth> fleet_writer(world);
  Wakeup wakeup;
  dds::Participant spy(secureOptions(domain, dds::kSpyIdentity), "swarm-view");
  dds::Reader<WorldDescription> reader(spy, {0, std::nullopt, "", &wakeup, "", "spy-latched"});
  dds::Participant launcher(secureOptions(domain, dds::kLauncherIdentity), "swarm-launch");
  dds::Reader<FleetTruth> fleet_reader(launcher, {0, std::nullopt, "", &wakeup, "", ""});
  WorldDescription d;
  d.scenario("the truth");
  d.header().seq(1);
  ASSERT_TRUE(writer.write(d));
  ASSERT_TRUE(wakeup.waitFor([&] { return reader.latest(0).has_value(); }, 30s));
  EXPECT_EQ(reader.latest(0)->scenario(), "the truth");
  // Best effort and volatile: written until it arrives.
  FleetTruth f;
  f.vehicles().resize(3);
  for (std::uint64_t seq = 1; seq <= 300 && !fleet_reader.latest(0); ++seq) {
    f.header().seq(seq);
    ASSERT_TRUE(fleet_writer.write(f));
    wakeup.waitFor([&] { return fleet_reader.latest(0).has_value(); }, 100ms);
  }
  ASSERT_TRUE(fleet_reader.latest(0).has_value());
  EXPECT_EQ(fleet_reader.latest(0)->vehicles().size(), 3u);
}

// What Participant's constructor says about bad credentials (std::invalid_argument: bad input).
std::string refusal(const dds::DdsOptions& options) {
  try {
    dds::Participant p(options, "refused");
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not as bad input: ") + e.what();
  }
  return "accepted";
}

TEST(Security, ExpiredOrWronglySignedCredentialsAreRefusedWithAClearError) {
  const int domain = test::claimDomain();
  const std::string dir = copyOfCerts();
  makeCerts(dir, {"--reissue", "agent-1", "--start", "20200101000000Z", "--end", "20200102000000Z", dir});
  std::string why = refusal(secureOptions(domain, dds::agentIdentity(1), dir));
  EXPECT_NE(why.find(dir + "/agent-1/identity.pem"), std::string::npos) << why;
  EXPECT_NE(why.find("expired"), std::string::npos) << why;
  EXPECT_NE(why.find("2020"), std::string::npos) << why;

  // Agent 2's certificate and key from another swarm's authority.
  const std::string other = test::makeTempDir("certs-other") + "/swarm";
  makeCerts(other, {other, "2"});
  for (const char* f : {"identity.pem", "key.pem"}) {
    fs::copy_file(other + "/agent-2/" + f, dir + "/agent-2/" + f, fs::copy_options::overwrite_existing);
  }
  why = refusal(secureOptions(domain, dds::agentIdentity(2), dir));
  EXPECT_NE(why.find(dir + "/agent-2/identity.pem"), std::string::npos) << why;
  EXPECT_NE(why.find("not accepted by the swarm's identity CA"), std::string::npos) << why;

  // Agent 3 granting itself every agent's partition: edited, the signature no longer holds; signed anew with
  // its own identity (a certificate of the swarm's), it is not the permissions CA's.
  const std::string permissions = dir + "/agent-3/permissions.smime";
  const auto every_partition = [](const std::string& file) {  // agent-3's partition -> agent-*
    std::string text = test::slurp(file);
    const std::size_t at = text.find("agent-3</partition>");
    ASSERT_NE(at, std::string::npos) << file;
    text.replace(at, 7, "agent-*");
    std::ofstream(file) << text;
  };
  every_partition(permissions);
  why = refusal(secureOptions(domain, dds::agentIdentity(3), dir));
  EXPECT_NE(why.find(permissions), std::string::npos) << why;
  EXPECT_NE(why.find("not signed by the swarm's permissions CA"), std::string::npos) << why;
  {
    const std::string xml = dir + "/agent-3/permissions.xml";
    every_partition(xml);
    std::string out;
    ASSERT_EQ(test::runCommand({"openssl", "smime", "-sign", "-text", "-in", xml, "-out", permissions, "-signer",
                                dir + "/agent-3/identity.pem", "-inkey", dir + "/agent-3/key.pem"},
                               &out),
              0)
        << out;
  }
  why = refusal(secureOptions(domain, dds::agentIdentity(3), dir));
  EXPECT_NE(why.find(permissions), std::string::npos) << why;
  EXPECT_NE(why.find("not signed by the swarm's permissions CA"), std::string::npos) << why;
  std::printf("refused: %s\n", why.c_str());

  // No such identity; no such folder.
  why = refusal(secureOptions(domain, dds::agentIdentity(9), dir));
  EXPECT_NE(why.find(dir + "/agent-9/identity.pem"), std::string::npos) << why;
  dds::DdsOptions o;
  EXPECT_THROW(o.resolveSecurity("/nonexistent/certs"), std::invalid_argument);

  // A process says so and exits 2 (bad input).
  std::string output;
  EXPECT_EQ(test::runCommand({test::binPath("swarm-agent"), "--scenario", kScenario, "--id", "1", "--domain",
                              std::to_string(domain), "--qos-profile", "localhost", "--secure", dir},
                             &output, 60.0),
            2)
      << output;
  EXPECT_NE(output.find("expired"), std::string::npos) << output;
}

TEST(Security, MakeCertsRefusesBadArgumentsAndNeverOverwrites) {
  const std::string script = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/make-certs";
  const std::string dir = test::makeTempDir("certs-args");
  std::string out;
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {dir + "/a", "0"}, {dir + "/a", "1", "1"}, {dir + "/a", "x"}, {dir + "/a", "01"}, {dir + "/a"}}) {
    std::vector<std::string> cmd = {"bash", script};
    cmd.insert(cmd.end(), args.begin(), args.end());
    EXPECT_EQ(test::runCommand(cmd, &out), 2) << ::testing::PrintToString(args) << out;
    EXPECT_FALSE(fs::exists(dir + "/a/ca.pem")) << out;
  }
  // A swarm's folder is never made over: its CA would no longer be the one the identities were signed by.
  const std::string ca = test::slurp(swarmCerts() + "/ca.pem");
  EXPECT_EQ(test::runCommand({"bash", script, swarmCerts(), "1"}, &out), 2) << out;
  EXPECT_NE(out.find(swarmCerts()), std::string::npos) << out;
  EXPECT_EQ(test::slurp(swarmCerts() + "/ca.pem"), ca);
}

// A secure mission (credentials made by the launcher) with an intruder injecting clocks, poses, plans and
// commands all along, and the three rogues beside it once its credentials exist: it succeeds, nothing of
// theirs arrives anywhere, and the flight is the plain mission's, bit for bit (lockstep does not depend on the
// transport). The spy reads it with its credentials only.
TEST(Security, ASecureMissionFliesAsThePlainOneAndHearsNoIntruder) {
  const test::Launch plain = test::runLaunch(kScenario, {"--no-plot"});
  ASSERT_EQ(plain.exit, 0) << plain.output;

  const int domain = test::claimDomain();
  const std::string certs = test::makeTempDir("certs-mission");
  auto intruder = startIntruder(domain, 300.0);
  test::Launch secure;
  std::thread launch([&] { secure = test::runLaunch(kScenario, {"--no-plot", "--secure", certs}, 240.0, domain); });
  // The spy with its credentials reads the swarm (without them it is one more intruder).
  const auto made = std::chrono::steady_clock::now() + 120s;
  while (!fs::exists(certs + "/spy/permissions.smime") && std::chrono::steady_clock::now() < made) {
    std::this_thread::sleep_for(50ms);
  }
  std::string spied;
  const auto spy = [&](const std::vector<std::string>& flags, const std::vector<std::string>& verb, std::string* out) {
    std::vector<std::string> cmd = {test::binPath("swarm-spy"), "--domain", std::to_string(domain)};
    cmd.insert(cmd.end(), flags.begin(), flags.end());
    cmd.insert(cmd.end(), verb.begin(), verb.end());
    return test::runCommand(cmd, out, 120.0);
  };
  std::vector<std::string> rogue_files;
  const std::vector<Rogue> cast = rogues(certs, false, &rogue_files);
  std::vector<std::unique_ptr<ChildProcess>> running;
  for (const std::string& file : rogue_files) running.push_back(startIntruder(domain, 300.0, file));
  const int spy_exit = spy({"--secure", certs}, {"echo", "swarm/pose", "--agent", "2", "--count", "3", "--timeout", "60"},
                           &spied);
  launch.join();
  intruder->signal(SIGTERM);
  const Heard heard = finish(*intruder, 20s);
  for (std::size_t i = 0; i < cast.size(); ++i) {
    running[i]->signal(SIGTERM);
    const Heard by_rogue = finish(*running[i], 20s);
    EXPECT_EQ(by_rogue.endpoints, 0) << cast[i].name;
    EXPECT_EQ(by_rogue.samples, 0) << cast[i].name;
  }
  EXPECT_EQ(spy_exit, 0) << spied;
  EXPECT_NE(spied.find("agent_id: 2"), std::string::npos) << spied;
  ASSERT_EQ(secure.exit, 0) << secure.output;
  test::expectSafeSuccess(secure.report);
  EXPECT_EQ(secure.report["secure"], true);
  for (const char* f : {"ca.pem", "permissions-ca.pem", "governance.smime", "agent-3/identity.pem"}) {
    EXPECT_TRUE(fs::exists(certs + "/" + f)) << f;
  }
  EXPECT_EQ(plain.report["secure"], false);
  EXPECT_GT(heard.rounds, 100);
  // (It does see that participants exist: DDS Security leaves their announcements (SPDP) in the clear, as
  // the authentication handshake needs them. Nothing after that: no topic, no endpoint, no sample.)
  EXPECT_EQ(heard.endpoints, 0) << "participants seen: " << heard.participants;
  EXPECT_EQ(heard.samples, 0);
  EXPECT_EQ(secure.report["rejected_commands"].value("total", 0), 0) << secure.report["rejected_commands"].dump();
  for (const auto& a : secure.report["agents"]) EXPECT_EQ(a.value("agent_rejected_samples", -1), 0) << a.dump();
  const std::string a = test::slurp(plain.out + "/ground_truth.csv"), b = test::slurp(secure.out + "/ground_truth.csv");
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "the secure mission flew differently";
}

// Eight vehicles secure in lockstep, against the same mission plain: both succeed and fly the same flight,
// byte for byte. Until two traps below the swarm's code were closed (a key buffer shared between threads,
// VOLATILE writers that kept a stale sample: docs/design.md, "Security") the secure one slowed to a tenth of
// real time and lost agents.
TEST(Security, EightVehiclesFlySecureAsTheyFlyPlain) {
  const test::Launch plain = test::runLaunch("circle-8", {"--no-plot"}, 300.0);
  ASSERT_EQ(plain.exit, 0) << plain.output;
  const test::Launch secure =
      test::runLaunch("circle-8", {"--no-plot", "--secure", test::makeTempDir("certs-circle")}, 300.0);
  ASSERT_EQ(secure.exit, 0) << secure.output;
  test::expectSafeSuccess(plain.report);
  test::expectSafeSuccess(secure.report);
  EXPECT_EQ(secure.report["secure"], true);
  const std::string a = test::slurp(plain.out + "/ground_truth.csv"), b = test::slurp(secure.out + "/ground_truth.csv");
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "the secure mission flew differently";
}

// An agent frozen (SIGSTOP) for longer than its participant's lease while the world waits for the swarm: the
// world and its peer drop it, but it does not drop them (their lease is longer). Once it is back, Fast DDS 2.9
// never authenticates it again (it only would if both sides had dropped each other). The agent notices that
// nothing comes while the world is there and starts a new participant, and the mission flies. It has not joined
// before it froze (agent 2 is not there yet, and an agent joins only once it hears every peer), so the world never
// saw its old participant answer: no takeover.
TEST(Security, AnAgentFrozenLongerThanItsLeaseBeforeTheStartReconnects) {
  const std::string shipped = test::slurp(std::string(SKYSWARM_SOURCE_DIR) + "/deploy/qos/skyswarm_qos.xml");
  const std::string five = "<leaseDuration><sec>5</sec></leaseDuration>";
  ASSERT_NE(shipped.find(five), std::string::npos);
  const std::string long_lease = test::makeTempDir("qos") + "/long_lease.xml";
  std::ofstream(long_lease) << std::regex_replace(shipped, std::regex(five), "<leaseDuration><sec>60</sec></leaseDuration>");
  test::MissionSetup s;
  s.scenario = kScenario;
  s.agent_binary = "swarm-agent";
  s.agents = 3;
  s.start_order = {1, 3};  // agent 2 comes once agent 3 is back: the world waits meanwhile
  s.world_args = {"--secure", swarmCerts(), "--log-level", "debug"};
  s.agent_args.assign(3, {"--secure", swarmCerts()});
  s.qos_file = long_lease;  // the world and agents 1 and 2 live 60 s in their peers' discovery without a word
  s.agent_qos_files[3] = std::string(SKYSWARM_SOURCE_DIR) + "/deploy/qos/skyswarm_qos.xml";  // agent 3: 5 s
  s.wall_timeout_s = 200;
  test::RunningMission m = test::startMission(s);
  const std::regex authenticated_line(R"('swarm-agent-3' \([0-9a-f.]+\) authenticated)");
  const auto authenticated = [&] { return std::regex_search(test::slurp(m.out_dir + "/world.log"), authenticated_line); };
  ASSERT_TRUE(eventually(authenticated, 60s)) << test::slurp(m.out_dir + "/world.log");
  std::this_thread::sleep_for(1s);  // it holds the waiting tick back: agent 2 is not there
  m.agents[3]->signal(SIGSTOP);
  std::this_thread::sleep_for(8s);  // longer than its lease
  m.agents[3]->signal(SIGCONT);
  test::startAgent(m, 2);
  const test::MissionRun run = test::finishMission(m);
  ASSERT_EQ(run.world_exit, 0) << run.world_log;
  test::expectSafeSuccess(run.report);
  // What agent 3's statuses say: it started a new participant (once: the old one was dropped).
  EXPECT_EQ(run.report["agents"][2].value("agent_reconnects", -1), 1) << run.report["agents"][2].dump(1);
  EXPECT_EQ(run.report["agents"][0].value("agent_reconnects", -1), 0);
  EXPECT_EQ(run.report["agents"][1].value("agent_reconnects", -1), 0);
  EXPECT_EQ(run.report["restarted_agents"], nlohmann::json::array()) << run.report.dump(1);
  for (int exit : run.agent_exits) EXPECT_EQ(exit, 0);
}

}  // namespace
}  // namespace swarm
