// What DDS Security costs (run, never asserted), plain against secure (PKI-DH authentication, access control,
// AES-GCM encryption of discovery, liveliness and data, credentials from scripts/make-certs):
//  1. the round trip of a small sample between two processes: agent 1 writes a swarm/pose (about 100 bytes),
//     agent 2 answers with one of its own, on the localhost profile (shared memory) and localhost-udp (UDP
//     loopback); median, p90 and p99 over --samples round trips after 200 unmeasured ones;
//  2. the CPU per tick of a whole lockstep mission (swarm-launch, --scenario, default forest-3): each agent's
//     whole-process CPU time per answered tick (the last line of its log, DDS threads included) and the
//     mission's wall time, the median over --missions runs of each.
//   bench_security [--samples N] [--scenario S] [--missions M]
// (bench_security --pong DOMAIN PROFILE [CERTS] is the answering process.)
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/core/paths.hpp"
#include "common/core/process.hpp"
#include "common/core/wakeup.hpp"
#include "common/dds/options.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

swarm::dds::DdsOptions options(int domain, const std::string& profile, const std::string& certs, unsigned agent) {
  swarm::dds::DdsOptions o;
  o.resolve(domain, profile, "");
  if (!certs.empty()) o.resolveSecurity(certs);
  return o.forAgents({1, 2}).as(swarm::dds::agentIdentity(agent));
}

swarm::Pose pose(std::uint32_t id, unsigned long long seq) {
  swarm::Pose p;
  p.agent_id(id);
  p.header().seq(seq);
  p.orientation().w(1.0);
  return p;
}

// Agent 2: answers each new pose of agent 1 with its own, of the same sequence number.
int pong(int domain, const std::string& profile, const std::string& certs) {
  std::signal(SIGTERM, onSignal);
  swarm::dds::Participant p(options(domain, profile, certs, 2), "bench-pong");
  swarm::Wakeup wakeup;
  swarm::dds::Reader<swarm::Pose> poses(p, {0, std::nullopt, "", &wakeup, "", ""});
  swarm::dds::Writer<swarm::Pose> w(p, 2);
  unsigned long long answered = 0;
  while (!g_stop) {
    wakeup.waitFor([&] { return g_stop || (poses.latest(1) && poses.latest(1)->header().seq() != answered); },
                   std::chrono::milliseconds(100));
    if (const auto in = poses.latest(1); in && in->header().seq() != answered) {
      answered = in->header().seq();
      w.write(pose(2, answered));
    }
  }
  return 0;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

// Round trips [us] of agent 1's pose to agent 2 and back.
std::vector<double> roundTrips(const std::string& self, int domain, const std::string& profile,
                               const std::string& certs, int samples) {
  swarm::dds::Participant p(options(domain, profile, certs, 1), "bench-ping");
  swarm::Wakeup wakeup;
  swarm::dds::Reader<swarm::Pose> poses(p, {0, std::nullopt, "", &wakeup, "", ""});
  swarm::dds::Writer<swarm::Pose> w(p, 1);
  std::vector<std::string> cmd = {self, "--pong", std::to_string(domain), profile};
  if (!certs.empty()) cmd.push_back(certs);
  swarm::ChildProcess::Options o;
  o.stdout_file = "/dev/null";
  swarm::ChildProcess peer(cmd, o);
  std::vector<double> out;
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  while (!(w.matchedReaders() >= 2 && poses.matchedWriters() >= 2) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!(w.matchedReaders() >= 2 && poses.matchedWriters() >= 2)) {
    std::fprintf(stderr, "bench_security: the two processes never matched (%s%s)\n", profile.c_str(),
                 certs.empty() ? "" : ", secure");
    return out;
  }
  constexpr int kWarmUp = 200;
  for (int i = 1; i <= kWarmUp + samples; ++i) {
    const auto seq = static_cast<unsigned long long>(i);
    const auto t0 = Clock::now();
    w.write(pose(1, seq));
    if (!wakeup.waitFor([&] { return poses.latest(2) && poses.latest(2)->header().seq() == seq; },
                        std::chrono::seconds(5))) {
      std::fprintf(stderr, "bench_security: no answer to round trip %d\n", i);
      break;
    }
    if (i > kWarmUp) out.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  peer.stop();
  return out;
}

struct Mission {
  double wall_s = 0, cpu_ms_per_tick = 0;  // the agents' mean
  bool success = false;
};

Mission fly(const std::string& scenario, const std::string& out, const std::string& certs) {
  std::vector<std::string> cmd = {swarm::executableDir() + "/swarm-launch", scenario, "--out", out, "--no-plot"};
  if (!certs.empty()) cmd.insert(cmd.end(), {"--secure", certs});
  swarm::ChildProcess::Options o;
  o.stdout_file = out + ".log";
  fs::create_directories(fs::path(out).parent_path());
  swarm::ChildProcess launch(cmd, o);
  launch.wait(std::chrono::minutes(15));
  Mission m;
  std::ifstream report(out + "/report.json");
  if (!report) return m;
  const nlohmann::json r = nlohmann::json::parse(report);
  m.success = r.value("success", false);
  m.wall_s = r.value("wall_time_s", 0.0);
  const std::regex line(R"(whole process ([0-9.]+) ms of CPU per tick)");
  int agents = 0;
  for (const auto& a : r["agents"]) {
    std::ifstream log(out + "/logs/agent-" + std::to_string(a.value("id", 0)) + ".log");
    std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    std::smatch match;
    for (auto it = std::sregex_iterator(text.begin(), text.end(), line); it != std::sregex_iterator(); ++it) {
      match = *it;
    }
    if (!match.empty()) {
      m.cpu_ms_per_tick += std::stod(match[1]);
      ++agents;
    }
  }
  if (agents > 0) m.cpu_ms_per_tick /= agents;
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_security: what DDS Security costs, plain against secure");
  int samples = 2000, missions = 3;
  std::string scenario = "forest-3";
  std::vector<std::string> pong_args;
  app.add_option("--samples", samples, "round trips per profile and mode")->check(CLI::PositiveNumber);
  app.add_option("--scenario", scenario, "the lockstep mission for the CPU per tick");
  app.add_option("--missions", missions, "missions per mode (0: none)")->check(CLI::NonNegativeNumber);
  app.add_option("--pong", pong_args, "(internal) the answering process: DOMAIN PROFILE [CERTS]")->expected(2, 3);
  CLI11_PARSE(app, argc, argv);
  if (!pong_args.empty()) return pong(std::stoi(pong_args[0]), pong_args[1], pong_args.size() > 2 ? pong_args[2] : "");

  const std::string work = fs::temp_directory_path() / ("bench_security-" + std::to_string(getpid()));
  const std::string certs = work + "/certs";
  fs::create_directories(work);
  swarm::ChildProcess::Options quiet;
  quiet.stdout_file = work + "/make-certs.log";
  swarm::ChildProcess make({"bash", swarm::shareDir() + "/make-certs", certs, "1", "2"}, quiet);
  if (make.wait(std::chrono::minutes(2)) != 0) {
    std::fprintf(stderr, "bench_security: make-certs failed (%s)\n", quiet.stdout_file.c_str());
    return 1;
  }
  const int domain = swarm::dds::claimFreeDomain(100, 199);
  const std::string self = swarm::executableDir() + "/bench_security";

  std::printf("round trip of a swarm/pose sample between two processes, %d samples [us]\n", samples);
  std::printf("%-14s %-7s %9s %9s %9s\n", "profile", "mode", "median", "p90", "p99");
  for (const std::string profile : {"localhost", "localhost-udp"}) {
    double plain_median = 0;
    for (const bool secure : {false, true}) {
      const std::vector<double> rtt = roundTrips(self, domain, profile, secure ? certs : "", samples);
      const double median = quantile(rtt, 0.5);
      if (!secure) plain_median = median;
      std::printf("%-14s %-7s %9.1f %9.1f %9.1f%s\n", profile.c_str(), secure ? "secure" : "plain", median,
                  quantile(rtt, 0.9), quantile(rtt, 0.99),
                  secure ? ("   (x" + std::to_string(median / plain_median).substr(0, 4) + ")").c_str() : "");
      std::fflush(stdout);
    }
  }

  if (missions > 0) {
    std::printf("\nlockstep mission %s, %d per mode: the agents' whole-process CPU per tick, the mission's wall time\n",
                scenario.c_str(), missions);
    std::printf("%-7s %18s %14s %8s\n", "mode", "CPU/tick [ms]", "wall [s]", "success");
    const std::string mission_certs = work + "/mission-certs";  // made by swarm-launch for the scenario
    double plain_cpu = 0;
    for (const bool secure : {false, true}) {
      std::vector<double> cpu, wall;
      int ok = 0;
      for (int i = 0; i < missions; ++i) {
        const Mission m = fly(scenario, work + "/" + (secure ? "secure-" : "plain-") + std::to_string(i),
                              secure ? mission_certs : "");
        cpu.push_back(m.cpu_ms_per_tick);
        wall.push_back(m.wall_s);
        ok += m.success;
      }
      const double c = quantile(cpu, 0.5);
      if (!secure) plain_cpu = c;
      std::printf("%-7s %18.3f %14.1f %6d/%d%s\n", secure ? "secure" : "plain", c, quantile(wall, 0.5), ok, missions,
                  secure ? ("   (CPU x" + std::to_string(c / plain_cpu).substr(0, 4) + ")").c_str() : "");
      std::fflush(stdout);
    }
  }
  fs::remove_all(work);
  return 0;
}
