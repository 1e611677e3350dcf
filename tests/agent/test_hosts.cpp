// Separate hosts: the world and each agent in a network namespace of its own, joined by a bridge in a
// namespace of its own (nothing is added to this machine's own namespace, and nothing can leave). Every
// process runs on the `network` profile bound to its namespace's one interface, and a whole mission flies:
// with multicast discovery, through a discovery server (the world's --serve-discovery), and in realtime mode
// with a delay of 20 +- 5 ms on every packet every host sends, and with setpoint commands under 100 ms each way
// or 10 % / 30 % loss, and circle-8 and forest-3 over 10 % loss and 50 ms each way (netem's job, done in user
// space through NFQUEUE by swarm_link_shaper, because this kernel has no netem), each link with a control run
// that turns its handling off. Each time: the report (success, no collision, min separation >= d_uav, every
// agent mapped with most of its scans), every socket of every process on its namespace's address (or a
// multicast listener), and each agent host received about its own scans only.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/core/process.hpp"
#include "tests/support/mission_runner.hpp"
#include "tests/support/report_checks.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) { return test::slurp(p.string()); }

// The private network. Each namespace is held by a sleeping process made with `unshare --net` (no mount, no
// name under /run/netns: it disappears with its process), and commands enter it with `nsenter --net`. One
// namespace holds the bridge; host i (0 = the world) has interface eth0 at 198.18.0.(10 + i)/24 (the
// benchmarking range: never routed, and here not even reachable from this machine's own namespace).
class PrivateNetwork {
 public:
  explicit PrivateNetwork(int hosts) {
    sw_ = makeNamespace();
    ok_ = sw_ != nullptr && in(*sw_, {"ip", "link", "add", "br0", "type", "bridge"}) &&
          in(*sw_, {"ip", "link", "set", "br0", "up"});
    for (int i = 0; ok_ && i < hosts; ++i) {
      auto h = makeNamespace();
      const std::string port = "p" + std::to_string(i);
      ok_ = h != nullptr &&
            in(*sw_, {"ip", "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns",
                      std::to_string(h->pid())}) &&
            in(*sw_, {"ip", "link", "set", port, "master", "br0", "up"}) &&
            in(*h, {"ip", "addr", "add", address(i) + "/24", "dev", "eth0"}) &&
            in(*h, {"ip", "link", "set", "eth0", "up"}) && in(*h, {"ip", "route", "add", "224.0.0.0/4", "dev", "eth0"});
      if (h != nullptr) hosts_.push_back(std::move(h));
    }
  }
  ~PrivateNetwork() {
    stopShaping();
    for (auto& h : hosts_) h->stop(std::chrono::milliseconds(500));
    if (sw_ != nullptr) sw_->stop(std::chrono::milliseconds(500));
  }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  static std::string address(int i) { return "198.18.0." + std::to_string(10 + i); }
  // `cmd` as it runs inside host i.
  std::vector<std::string> on(int i, const std::vector<std::string>& cmd) const { return entering(*hosts_[i], cmd); }

  // Delay (uniform in mean +- jitter) and loss on every packet every host sends, as `tc qdisc add dev eth0 root
  // netem delay MEAN JITTER loss LOSS%` would (this kernel has no netem): an iptables rule in each host hands
  // its outgoing packets to NFQUEUE, where a swarm_link_shaper in that namespace holds or drops them.
  bool shape(double mean_ms, double jitter_ms, double loss = 0.0) {
    for (std::size_t i = 0; i < hosts_.size(); ++i) {
      ChildProcess::Options o;
      o.capture_stdout = true;
      auto shaper = std::make_unique<ChildProcess>(
          entering(*hosts_[i], {test::binPath("swarm_link_shaper"), "--queue", "0", "--delay-ms",
                                std::to_string(mean_ms), "--jitter-ms", std::to_string(jitter_ms), "--loss",
                                std::to_string(loss), "--seed", std::to_string(i + 1)}),
          o);
      const auto line = shaper->readLine(std::chrono::seconds(10));
      if (!line || line->find("ready") == std::string::npos) {
        error_ = "swarm_link_shaper did not start: " + line.value_or("(nothing)");
        return false;
      }
      shapers_.push_back(std::move(shaper));
      if (!in(*hosts_[i], {"iptables", "-A", "OUTPUT", "-o", "eth0", "-j", "NFQUEUE", "--queue-num", "0"})) {
        return false;
      }
    }
    return true;
  }
  // Hosts a and b stop hearing each other (host a drops every packet from b and every packet to b, multicast
  // included), while both still reach everyone else; `on = false` mends the link.
  bool cut(int a, int b, bool on = true) {
    const std::string other = address(b);
    const std::string op = on ? "-A" : "-D";
    return in(*hosts_[a], {"iptables", op, "INPUT", "-s", other, "-j", "DROP"}) &&
           in(*hosts_[a], {"iptables", op, "OUTPUT", "-d", other, "-j", "DROP"});
  }
  // Stops the shapers; the packets each one delayed and dropped.
  struct Shaped {
    long long delayed = -1, dropped = -1;
  };
  std::vector<Shaped> stopShaping() {
    std::vector<Shaped> out;
    for (auto& s : shapers_) {
      s->signal(SIGTERM);
      Shaped n;
      while (const auto line = s->readLine(std::chrono::seconds(5))) {
        std::sscanf(line->c_str(), "delayed %lld packets, dropped %lld", &n.delayed, &n.dropped);
      }
      s->stop();
      out.push_back(n);
    }
    shapers_.clear();
    return out;
  }
  // The smallest round trip of 20 pings from host `from` to host `to` [ms], -1 if none came back.
  double minRoundTripMs(int from, int to) const {
    std::string out;
    test::runCommand(on(from, {"ping", "-c", "20", "-i", "0.1", "-q", address(to)}), &out);
    double min = -1, avg, max;
    const auto at = out.find("rtt min/avg/max");
    if (at != std::string::npos) std::sscanf(out.c_str() + out.find('=', at) + 1, "%lf/%lf/%lf", &min, &avg, &max);
    return min;
  }
  // Bytes the bridge sent to host i (what host i received), and what it sent.
  long long receivedBy(int i) const { return counter(i, 9); }
  long long sentBy(int i) const { return counter(i, 1); }

 private:
  static std::vector<std::string> entering(const ChildProcess& holder, const std::vector<std::string>& cmd) {
    std::vector<std::string> full = {"nsenter", "--target", std::to_string(holder.pid()), "--net"};
    full.insert(full.end(), cmd.begin(), cmd.end());
    return full;
  }
  // A new network namespace, held by a sleeper; nullptr if unshare failed.
  std::unique_ptr<ChildProcess> makeNamespace() {
    auto holder = std::make_unique<ChildProcess>(std::vector<std::string>{"unshare", "--net", "sleep", "infinity"},
                                                 ChildProcess::Options{});
    std::error_code ec;
    const auto own = fs::read_symlink("/proc/self/ns/net", ec);
    for (int i = 0; i < 100; ++i) {  // until unshare has switched the sleeper into its own namespace
      const auto theirs = fs::read_symlink("/proc/" + std::to_string(holder->pid()) + "/ns/net", ec);
      if (!ec && theirs != own) return holder;
      if (holder->wait(std::chrono::milliseconds(20))) break;
    }
    error_ = "unshare --net did not make a network namespace";
    return nullptr;
  }
  bool in(const ChildProcess& holder, const std::vector<std::string>& cmd) {
    std::string out;
    if (test::runCommand(entering(holder, cmd), &out) == 0) return true;
    error_ = out;
    for (const std::string& c : cmd) error_ += " " + c;
    return false;
  }
  // Field `column` (1 = rx bytes, 9 = tx bytes) of bridge port p<i> in the switch's /proc/net/dev.
  long long counter(int i, int column) const {
    std::string out;
    test::runCommand(entering(*sw_, {"cat", "/proc/net/dev"}), &out);
    std::istringstream in(out);
    std::string line;
    const std::string name = "p" + std::to_string(i) + ":";
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::string first;
      row >> first;
      if (first != name) continue;
      long long v = 0;
      for (int c = 1; c <= column; ++c) row >> v;
      return v;
    }
    return -1;
  }
  bool ok_ = false;
  std::string error_;
  std::unique_ptr<ChildProcess> sw_;
  std::vector<std::unique_ptr<ChildProcess>> hosts_;
  std::vector<std::unique_ptr<ChildProcess>> shapers_;  // one per host while delay() is on
};

// The local IPv4 addresses of a process's UDP and TCP sockets (its namespace's /proc tables, its own fds).
std::vector<std::string> socketAddresses(pid_t pid) {
  std::set<std::string> inodes;
  std::error_code ec;
  for (const auto& fd : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
    const std::string t = fs::read_symlink(fd.path(), ec).string();
    if (t.rfind("socket:[", 0) == 0) inodes.insert(t.substr(8, t.size() - 9));
  }
  std::vector<std::string> out;
  for (const char* table : {"udp", "tcp", "udp6", "tcp6"}) {
    std::istringstream in(slurp("/proc/" + std::to_string(pid) + "/net/" + table));
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::string slot, local, remote, state, queues, timer, retr, uid, timeout, inode;
      row >> slot >> local >> remote >> state >> queues >> timer >> retr >> uid >> timeout >> inode;
      if (!inodes.count(inode)) continue;
      if (std::string(table).find('6') != std::string::npos) {
        out.push_back(std::string("IPv6 ") + local);
        continue;
      }
      const unsigned long a = std::stoul(local.substr(0, 8), nullptr, 16);  // little-endian hex
      char text[32];
      std::snprintf(text, sizeof text, "%lu.%lu.%lu.%lu", a & 0xff, (a >> 8) & 0xff, (a >> 16) & 0xff, a >> 24);
      out.push_back(text);
    }
  }
  return out;
}

struct HostsRun {
  nlohmann::json report;
  std::string logs;
  std::vector<std::string> stray_sockets;  // "host: address" of sockets outside the host's address
  std::vector<long long> received;         // bytes each host received
  long long world_sent = 0;
  std::vector<std::string> agent_logs;  // agent k's at k - 1
};

// The mission `scenario` with the world on host 0 and agent k on host k, all on the network profile.
// `meanwhile`: called once every process has started.
HostsRun fly(PrivateNetwork& net, const std::string& scenario, int agents, const std::vector<std::string>& world_extra,
             const std::vector<std::string>& agent_extra, const std::function<void()>& meanwhile = {}) {
  HostsRun r;
  const std::string out = test::makeTempDir("skyswarm-hosts");
  const std::string domain = std::to_string(test::claimDomain());
  auto start = [&](int host, const std::vector<std::string>& args, const std::string& log) {
    std::vector<std::string> cmd = net.on(host, args);
    for (const std::string& a : {std::string("--domain"), domain, std::string("--qos-profile"), std::string("network"),
                                 std::string("--interface"), std::string("eth0")}) {
      cmd.push_back(a);
    }
    ChildProcess::Options o;
    o.stdout_file = out + "/" + log;
    return std::make_unique<ChildProcess>(cmd, o);
  };
  std::vector<std::string> world = {test::binPath("swarm-world"), "--scenario", scenario, "--out", out + "/world"};
  world.insert(world.end(), world_extra.begin(), world_extra.end());
  auto w = start(0, world, "world.log");
  std::vector<std::unique_ptr<ChildProcess>> a;
  for (int k = 1; k <= agents; ++k) {
    std::vector<std::string> cmd = {
        test::binPath("swarm-agent"), "--scenario", scenario, "--id", std::to_string(k), "--out", out + "/world"};
    cmd.insert(cmd.end(), agent_extra.begin(), agent_extra.end());
    a.push_back(start(k, cmd, "agent-" + std::to_string(k) + ".log"));
  }
  if (meanwhile) meanwhile();
  // While they fly: every socket of every process, once every agent has joined.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (slurp(out + "/world.log").find("agents joined") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  auto check = [&](const ChildProcess& p, int host) {
    const std::vector<std::string> sockets = socketAddresses(p.pid());
    if (sockets.empty()) r.stray_sockets.push_back("host " + std::to_string(host) + ": no socket seen (process gone?)");
    std::set<std::string> distinct(sockets.begin(), sockets.end());
    std::printf("host %d: %zu sockets on", host, sockets.size());
    for (const std::string& d : distinct) std::printf(" %s", d.c_str());
    std::printf("\n");
    for (const std::string& s : sockets) {
      if (s != PrivateNetwork::address(host) && s != "0.0.0.0" && s.rfind("239.", 0) != 0) {
        r.stray_sockets.push_back("host " + std::to_string(host) + ": " + s);
      }
    }
  };
  check(*w, 0);
  for (int k = 1; k <= agents; ++k) check(*a[k - 1], k);
  const auto status = w->wait(std::chrono::seconds(400));
  if (!status) w->stop();
  for (auto& p : a) {
    if (!p->wait(std::chrono::seconds(15))) p->stop();
  }
  for (int h = 0; h <= agents; ++h) r.received.push_back(net.receivedBy(h));
  r.world_sent = net.sentBy(0);
  r.logs = slurp(out + "/world.log");
  for (int k = 1; k <= agents; ++k) r.agent_logs.push_back(slurp(out + "/agent-" + std::to_string(k) + ".log"));
  const std::string report = slurp(out + "/world/report.json");
  r.report = nlohmann::json::parse(report, nullptr, false);  // discarded (not an object) when absent or torn
  if (r.report.is_object() && r.report.value("success", false)) {
    fs::remove_all(out);
  } else {  // what each process said, so that a failure far away (CI) tells why
    for (int k = 1; k <= agents; ++k) r.logs += "\n--- agent " + std::to_string(k) + "\n" + r.agent_logs[k - 1];
    std::printf("the failed run's logs are kept in %s\n", out.c_str());
  }
  return r;
}

void expectSafeSuccess(const HostsRun& r) {
  ASSERT_TRUE(r.report.is_object()) << "no report\n" << r.logs;
  auto num = [&](const char* key) { return r.report[key].is_number() ? r.report[key].get<double>() : -1.0; };
  std::printf("%s: %s, %.1f s sim in %.1f s wall (%.1f s running: %.3fx, %.2f s of sim slipped), min separation "
              "%.2f m, SPL %.2f\n",
              r.report.value("scenario", "?").c_str(), r.report.value("success", false) ? "success" : "FAILED",
              num("sim_time_s"), num("wall_time_s"), num("run_wall_time_s"), num("realtime_factor"),
              num("sim_time_slipped_s"), num("min_separation_m"), num("spl"));
  test::expectSafeSuccess(r.report);
  // Each agent mapped with most of its scans (10 Hz of sim time): a link that loses them flies blind.
  for (const auto& a : r.report["agents"]) {
    const double scans =
        a.value("planning", nlohmann::json::object()).value("mapping_ms", nlohmann::json::object()).value("count", 0.0);
    std::printf("agent %u integrated %.0f scans\n", a["id"].get<unsigned>(), scans);
    EXPECT_GE(scans, 0.5 * 10.0 * num("sim_time_s")) << "agent " << a["id"] << " mapped with few of its scans";
  }
  EXPECT_TRUE(r.stray_sockets.empty()) << ::testing::PrintToString(r.stray_sockets);
}

class Hosts : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(geteuid(), 0u) << "network namespaces need root (CI runs as root); run the netns label as root";
    net_ = std::make_unique<PrivateNetwork>(4);
    ASSERT_TRUE(net_->ok()) << "could not build the private network: " << net_->error();
  }
  std::unique_ptr<PrivateNetwork> net_;
};

TEST_F(Hosts, MulticastDiscoveryFliesTheForestAndEachAgentReceivesOnlyItsOwnScans) {
  const HostsRun r = fly(*net_, "forest-3", 3, {}, {});
  ASSERT_NO_FATAL_FAILURE(expectSafeSuccess(r));
  // Without per-agent partitions every agent host would receive every scan: about what the world sent.
  for (int k = 1; k <= 3; ++k) {
    std::printf("host %d received %lld bytes; the world sent %lld\n", k, r.received[k], r.world_sent);
    EXPECT_LT(static_cast<double>(r.received[k]), 0.6 * static_cast<double>(r.world_sent)) << "host " << k;
  }
}

TEST_F(Hosts, ThroughTheWorldsDiscoveryServer) {
  const std::string server = PrivateNetwork::address(0) + ":11811";
  const HostsRun r = fly(*net_, "head-on-2", 2, {"--serve-discovery", "11811"}, {"--discovery-server", server});
  ASSERT_NO_FATAL_FAILURE(expectSafeSuccess(r));
}

// Two agents that cannot hear each other at first, while both reach the world, for longer than the world waits
// for a silent agent (lost_agent_timeout_s, 5 s), as when the DDS Security handshake of one pair is slow on a
// loaded host: neither joins before they hear each other (their logs say whom they wait for), and then the
// mission flies. Had they joined, each would have waited for the other's first samples until the world
// declared both lost.
TEST_F(Hosts, TwoAgentsThatCannotHearEachOtherYetHoldTheStartUntilTheyDo) {
  ASSERT_TRUE(net_->cut(1, 2)) << "could not cut host 1 from host 2";
  const HostsRun r = fly(*net_, "head-on-2", 2, {}, {}, [&] {
    std::this_thread::sleep_for(std::chrono::seconds(10));
    EXPECT_TRUE(net_->cut(1, 2, false)) << "could not mend the link";
  });
  ASSERT_NO_FATAL_FAILURE(expectSafeSuccess(r));
  // The world's first running tick waited for the link to be mended (10 s after every process started): the
  // report's wall time before the run.
  const double waited = r.report["wall_time_s"].get<double>() - r.report["run_wall_time_s"].get<double>();
  EXPECT_GE(waited, 9.0) << r.report.dump(1);
}

// DDS Security across hosts (credentials from scripts/make-certs, the same folder on every host): with
// multicast discovery, and with announcements to named peers instead (the compose set-up, where multicast does
// not carry and Fast DDS 2.9's discovery server has no security).
std::string swarmCerts() {
  static const std::string dir = [] {
    const std::string d = test::makeTempDir("skyswarm-hosts-certs") + "/swarm";
    std::string out;
    EXPECT_EQ(test::runCommand({"bash", std::string(SKYSWARM_SOURCE_DIR) + "/scripts/make-certs", d, "1", "2", "3"},
                               &out, 120.0),
              0)
        << out;
    return d;
  }();
  return dir;
}

TEST_F(Hosts, SecureWithMulticastDiscovery) {
  const HostsRun r = fly(*net_, "forest-3", 3, {"--secure", swarmCerts()}, {"--secure", swarmCerts()});
  ASSERT_NO_FATAL_FAILURE(expectSafeSuccess(r));
  EXPECT_EQ(r.report["secure"], true);
}

TEST_F(Hosts, SecureWithAnnouncementsToNamedPeers) {
  const std::string peers =
      PrivateNetwork::address(0) + "," + PrivateNetwork::address(1) + "," + PrivateNetwork::address(2);
  const std::vector<std::string> extra = {"--secure", swarmCerts(), "--peers", peers};
  const HostsRun r = fly(*net_, "head-on-2", 2, extra, extra);
  ASSERT_NO_FATAL_FAILURE(expectSafeSuccess(r));
  EXPECT_EQ(r.report["secure"], true);
}

// Realtime across hosts with every packet every host sends delayed, and some lost (the fault tests' link
// faults): the loop delay is predicted (agent/control/latency_predictor), lost samples are repaired by
// reliable DDS or superseded by the next one.
struct LinkFault {
  const char* name;
  double delay_ms, jitter_ms, loss;
  bool setpoints = false;  // the agents command setpoints, not rotor speeds (swarm-agent --command)
  const char* scenario = "head-on-2";
  int agents = 2;  // each on its own host
  // The control: this link's handling turned off, so that the same assertions must fail. "section.flag" sets
  // a test-only scenario flag to false; the others fly with an edited copy of the QoS file:
  // "lidar_history_1" keeps 1 scan per key on swarm/lidar instead of 4, "realtime_readers_reliable" makes the
  // best-effort realtime readers of the clock and the commands reliable.
  const char* unhandled = "";
};

// The scenario and extra process flags a link test flies with: its own, or its control's (in `dir`).
struct Flown {
  std::string scenario;
  std::vector<std::string> extra;
};
Flown withoutTheHandling(const LinkFault& f, const std::string& dir) {
  const std::string unhandled = f.unhandled;
  if (unhandled.empty()) return {f.scenario, {}};
  // QoS edits: in the data_reader or data_writer profile named `profile`, `from` becomes `to`.
  struct Edit {
    const char *kind, *profile, *from, *to;
  };
  std::vector<Edit> edits;
  if (unhandled == "lidar_history_1") {
    for (const char* kind : {"data_writer", "data_reader"}) {
      edits.push_back({kind, "swarm/lidar", "<depth>4</depth>", "<depth>1</depth>"});
      edits.push_back({kind, "swarm/lidar", "<max_samples_per_instance>4</", "<max_samples_per_instance>1</"});
    }
  } else if (unhandled == "realtime_readers_reliable") {
    for (const char* profile : {"swarm/clock/realtime", "swarm/control/realtime"}) {
      edits.push_back({"data_reader", profile, "<kind>BEST_EFFORT</kind>", "<kind>RELIABLE</kind>"});
    }
  }
  if (!edits.empty()) {
    std::string xml = test::slurp(std::string(SKYSWARM_SOURCE_DIR) + "/deploy/qos/skyswarm_qos.xml");
    for (const Edit& e : edits) {
      const auto at = xml.find(std::string("<") + e.kind + " profile_name=\"" + e.profile + "\">");
      const auto from = at == std::string::npos ? at : xml.find(e.from, at);
      EXPECT_LT(from, xml.find(std::string("</") + e.kind + ">", at)) << e.profile << ": no " << e.from;
      if (from != std::string::npos) xml.replace(from, std::string(e.from).size(), e.to);
    }
    const std::string file = dir + "/qos-" + unhandled + ".xml";
    std::ofstream(file) << xml;
    return {f.scenario, {"--qos-file", file}};
  }
  // A block section ("world:" on a line of its own) gets the flag as its first entry; else it is appended.
  const std::string section = unhandled.substr(0, unhandled.find('.'));
  const std::string flag = unhandled.substr(unhandled.find('.') + 1);
  std::string yaml = test::slurp(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/" + f.scenario + ".yaml");
  const std::string block = "\n" + section + ":\n";
  if (const auto at = yaml.find(block); at != std::string::npos) {
    yaml.insert(at + block.size(), "  " + flag + ": false\n");
  } else {
    yaml += section + ": {" + flag + ": false}\n";
  }
  const std::string file = dir + "/" + f.scenario + "-without-" + flag + ".yaml";
  std::ofstream(file) << yaml;
  return {file, {}};
}

class HostsLink : public Hosts, public ::testing::WithParamInterface<LinkFault> {
 protected:
  void SetUp() override {
    ASSERT_EQ(geteuid(), 0u) << "network namespaces need root (CI runs as root); run the netns label as root";
    net_ = std::make_unique<PrivateNetwork>(1 + std::max(3, GetParam().agents));
    ASSERT_TRUE(net_->ok()) << "could not build the private network: " << net_->error();
  }
};

TEST_P(HostsLink, RealtimeFlies) {
  const LinkFault f = GetParam();
  ASSERT_TRUE(net_->shape(f.delay_ms, f.jitter_ms, f.loss)) << net_->error();
  // Each way at least delay - jitter: the round trip between two hosts is at least twice that.
  const double rtt = net_->minRoundTripMs(1, 0);
  std::printf("round trip host 1 -> world: %.1f ms (min of 20 pings)\n", rtt);
  EXPECT_GE(rtt, 2 * (f.delay_ms - f.jitter_ms) - 0.5);
  const Flown flown = withoutTheHandling(f, test::makeTempDir("skyswarm-link-control"));
  std::vector<std::string> world = {"--clock", "realtime"};
  std::vector<std::string> agent = {"--command", f.setpoints ? "setpoints" : "rotor-speeds"};
  world.insert(world.end(), flown.extra.begin(), flown.extra.end());
  agent.insert(agent.end(), flown.extra.begin(), flown.extra.end());
  const HostsRun r = fly(*net_, flown.scenario, f.agents, world, agent);
  const std::vector<PrivateNetwork::Shaped> shaped = net_->stopShaping();
  for (std::size_t h = 0; h < shaped.size(); ++h) {
    std::printf("host %zu: %lld packets delayed, %lld dropped\n", h, shaped[h].delayed, shaped[h].dropped);
    if (h > 2) continue;
    EXPECT_GT(shaped[h].delayed, 1000) << "host " << h << " sent its traffic around the shaper";
    if (f.loss > 0) {  // the share dropped is the loss asked for, within a few per cent
      const double share =
          static_cast<double>(shaped[h].dropped) / static_cast<double>(shaped[h].delayed + shaped[h].dropped);
      EXPECT_NEAR(share, f.loss, 0.05) << "host " << h;
    }
  }
  ASSERT_NO_FATAL_FAILURE(expectSafeSuccess(r));
  // The delay asked for is the one the vehicles lived with in sim time: the world kept real time.
  test::expectRealtimeHeld(r.report);
}

std::string linkName(const ::testing::TestParamInfo<LinkFault>& p) { return p.param.name; }

// With rotor speeds over the link the agent closes the vehicle's attitude loop over DDS (100 Hz), and the
// loop-delay predictor holds it only while the delay is steady: 20 ms flies. With setpoints the controller
// next to the vehicle (in the world) closes the loops and bridges a late or lost setpoint along its
// derivatives: 100 ms each way and 10 % or 30 % loss fly; so do eight vehicles in a circle and three in the
// forest over 10 % loss and 50 ms each way, where nearly every scan needs a repair (swarm/lidar keeps 4).
INSTANTIATE_TEST_SUITE_P(
    Links, HostsLink,
    ::testing::Values(LinkFault{"Delay20ms", 20, 5, 0.0}, LinkFault{"SetpointsDelay100ms", 100, 10, 0.0, true},
                      LinkFault{"SetpointsLoss10PercentDelay20ms", 20, 5, 0.10, true},
                      LinkFault{"SetpointsLoss30PercentDelay20ms", 20, 5, 0.30, true},
                      LinkFault{"SetpointsCircle8Loss10PercentDelay50ms", 50, 5, 0.10, true, "circle-8", 8},
                      LinkFault{"SetpointsForest3Loss10PercentDelay50ms", 50, 5, 0.10, true, "forest-3", 3}),
    linkName);

// The controls: the same links with their handling turned off must go red. Disabled, as they fail by design;
// run them by hand: test_hosts --gtest_also_run_disabled_tests --gtest_filter='*LinksWithoutTheHandling*'.
// Measured: without the loop-delay prediction, agent 2 flew away (19 m/s, 20 m up) and never reached its goal;
// with 1 scan kept, each agent of the forest got 3-6 scans in 120 s and none reached its goal; with the realtime
// readers reliable, both vehicles' commands stalled behind repairs at 30 % loss and both went to failsafe by
// t = 7.5 s. (With setpoints,
// the controller next to the vehicle is the delay's handling: its control is DISABLED_RotorSpeedsCannotFly's
// Delay100ms. Its bridging along the setpoint's derivatives is not needed here: 100 ms, or 30 % loss, flew
// as well with the setpoint tracked as it came.)
INSTANTIATE_TEST_SUITE_P(DISABLED_LinksWithoutTheHandling, HostsLink,
                         ::testing::Values(LinkFault{"Delay20msWithoutLatencyPrediction", 20, 5, 0.0, false,
                                                     "head-on-2", 2, "planner.latency_prediction"},
                                           LinkFault{"SetpointsLoss30PercentDelay20msWithReliableRealtimeReaders", 20,
                                                     5, 0.30, true, "head-on-2", 2, "realtime_readers_reliable"},
                                           LinkFault{"SetpointsForest3Loss10PercentDelay50msWithLidarHistory1", 50, 5,
                                                     0.10, true, "forest-3", 3, "lidar_history_1"}),
                         linkName);

// Rotor speeds over links that rotor speeds cannot fly: with 100 ms each way one vehicle crashed and the
// other never reached its goal; with 10 % or 30 % loss the repairs of reliable DDS make the delay jitter and
// both crashed during the climb (measured; run them with --gtest_also_run_disabled_tests).
INSTANTIATE_TEST_SUITE_P(DISABLED_RotorSpeedsCannotFly, HostsLink,
                         ::testing::Values(LinkFault{"Delay100ms", 100, 10, 0.0},
                                           LinkFault{"Loss10PercentDelay20ms", 20, 5, 0.10},
                                           LinkFault{"Loss30PercentDelay20ms", 20, 5, 0.30}),
                         linkName);

}  // namespace
}  // namespace swarm
