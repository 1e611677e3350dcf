// swarm_soak: random missions with random faults for a given time (scripts/swarm soak [MINUTES]; not in CI).
// Each round picks a shipped scenario (the forest with a new seed and density), a clock, and a fault: none, an
// agent SIGKILLed or frozen for 2 s mid-flight (realtime), an agent that stops sharing trajectories, an agent
// SIGKILLed and started again 1 s later with its id (realtime), or the world SIGKILLed and started again 1 s
// later with --resume. It
// flies the mission (swarm-world and one swarm-agent per vehicle, on a private DDS domain) and checks:
//   - the report: no collision, every pair at least d_uav apart, every vehicle but the faulty one at its goal
//     (after a restart, every vehicle);
//   - memory: the peak RSS of the world and of each agent, per scenario, never grows by more than 25 % over
//     the first round of that scenario (a leak across rounds shows there);
//   - shared memory: nothing the round made is left in /dev/shm.
// Prints a line per round and a summary; exit 0 when every round passed, 1 otherwise.
//   swarm_soak [--minutes M] [--seed S]
#include <CLI/CLI.hpp>

#include <signal.h>
#include <stdlib.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <thread>

#include "common/config/planner_params.hpp"
#include "tests/support/mission_runner.hpp"

namespace {

using namespace swarm;
namespace fs = std::filesystem;

// SIGINT / SIGTERM: the round in flight is ended (its world stopped, so it writes its report) and the soak stops.
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

struct Round {
  std::string scenario, clock, fault;
  int agents = 0;
  unsigned faulty = 0;
};

long rssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return 0;
}

std::set<std::string> shmFiles() {
  std::set<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/dev/shm", ec)) out.insert(e.path().filename().string());
  return out;
}

// What the report says is wrong ("" when nothing).
std::string problems(const nlohmann::json& r, unsigned faulty) {
  if (!r.is_object()) return "no report";
  std::string why;
  if (r["collisions"]["obstacle"] != 0 || r["collisions"]["inter_agent"] != 0) why += "collision; ";
  if (!r["min_separation_m"].is_number() || r["min_separation_m"].get<double>() < config::PlannerParams().d_uav) {
    why += "separation below d_uav; ";
  }
  for (const auto& a : r["agents"]) {
    if (a["id"].get<unsigned>() != faulty && !a.value("reached_goal", false)) {
      why += "agent " + std::to_string(a["id"].get<unsigned>()) + " not at its goal; ";
    }
  }
  return why;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm_soak: random missions with random faults");
  double minutes = 30.0;
  unsigned seed = std::random_device{}();
  app.add_option("--minutes", minutes, "how long to run [min]")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "the random choice of rounds");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::mt19937 rng(seed);
  auto pick = [&](int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); };
  const std::string scenarios = std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/";
  // The soak's own folder (kept when a round failed: that round's outputs are copied there).
  std::string work = "/tmp/skyswarm-soak-XXXXXX";
  if (mkdtemp(work.data()) == nullptr) {
    std::perror("mkdtemp");
    return 1;
  }
  std::printf("soak: %.1f min, seed %u\n", minutes, seed);
  std::printf("%-5s %-22s %-9s %-22s %-8s %-10s %-10s %s\n", "round", "scenario", "clock", "fault", "min sep",
              "world MB", "agent MB", "result");

  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(60.0 * minutes);
  std::map<std::string, std::pair<long, long>> first_peak;  // by scenario: world, agent [kB]
  int rounds = 0, failed = 0;
  while (std::chrono::steady_clock::now() < end && !g_stop) {
    ++rounds;
    Round r;
    const int kind = pick(4);
    const char* names[] = {"forest-3", "transition-4", "head-on-2", "circle-8"};
    const int agents[] = {3, 4, 2, 8};
    r.scenario = names[kind];
    r.agents = agents[kind];
    std::string text = test::slurp(scenarios + r.scenario + ".yaml");
    if (kind == 0) {  // a new forest: seed and density
      const int forest_seed = 1000 + pick(9000), trunks = 20 + pick(51);
      text = std::regex_replace(text, std::regex("\nseed: [0-9]+"), "\nseed: " + std::to_string(forest_seed));
      text = std::regex_replace(text, std::regex("count: [0-9]+"), "count: " + std::to_string(trunks));
      r.scenario += " s" + std::to_string(forest_seed) + " n" + std::to_string(trunks);
    }
    const std::string file = work + "/round.yaml";
    std::ofstream(file) << text;
    // 0 none, 1 kill, 2 freeze, 3 silent trajectories, 4 kill and restart, 5 world killed and resumed. No agent
    // fault in the head-on: its peer must be there to test.
    int fault = r.agents > 2 ? pick(6) : (pick(2) == 0 ? 0 : 5);
    r.clock = fault == 1 || fault == 2 || fault == 4 || pick(2) == 0 ? "realtime" : "lockstep";
    r.faulty = fault == 0 || fault == 5 ? 0 : static_cast<unsigned>(1 + pick(r.agents));
    const double at = 4.0 + pick(5);

    test::MissionSetup setup;
    setup.scenario = file;
    setup.agent_binary = "swarm-agent";
    setup.agents = r.agents;
    setup.wall_timeout_s = 400;
    if (r.clock == "realtime") setup.world_args = {"--clock", "realtime"};
    if (fault == 3) {
      setup.agent_args.resize(r.faulty);
      setup.agent_args[r.faulty - 1] = {"--inject-fault", "silent-trajectories@" + std::to_string(at)};
      r.fault = "agent " + std::to_string(r.faulty) + " silent trajectories";
      r.faulty = 0;  // it still flies to its goal
    }
    const std::set<std::string> shm_before = shmFiles();
    test::RunningMission m = test::startMission(setup);
    long world_peak = 0, agent_peak = 0;
    auto sample = [&] {
      world_peak = std::max(world_peak, rssKb(m.world->pid()));
      for (auto& [id, a] : m.agents) agent_peak = std::max(agent_peak, rssKb(a->pid()));
    };
    if (fault == 1 || fault == 2 || fault == 4 || fault == 5) {
      while (test::simTimeOf(m) < at && !m.world->poll() && !g_stop) {
        sample();
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      const std::string victim = "agent " + std::to_string(r.faulty);
      if (m.world->poll()) fault = -1;  // the mission ended before the fault was due: nothing to inject
      switch (fault) {
        case -1:
          r.fault = "none (mission over)";
          r.faulty = 0;
          break;
        case 1:
          m.agents.at(static_cast<int>(r.faulty))->signal(SIGKILL);
          r.fault = victim + " killed";
          break;
        case 2:
          m.agents.at(static_cast<int>(r.faulty))->signal(SIGSTOP);
          std::this_thread::sleep_for(std::chrono::seconds(2));
          m.agents.at(static_cast<int>(r.faulty))->signal(SIGCONT);
          r.fault = victim + " frozen 2 s";
          break;
        case 4:
          m.agents.at(static_cast<int>(r.faulty))->signal(SIGKILL);
          std::this_thread::sleep_for(std::chrono::seconds(1));
          test::restartAgent(m, static_cast<int>(r.faulty));
          r.fault = victim + " restarted";
          r.faulty = 0;  // it must finish too
          break;
        default:  // 5
          m.world->signal(SIGKILL);
          std::this_thread::sleep_for(std::chrono::seconds(1));
          test::restartWorld(m, {"--resume"});
          r.fault = "world resumed";
          r.faulty = 0;
          break;
      }
    }
    if (r.fault.empty()) r.fault = "none";
    while (!m.world->poll()) {
      if (g_stop) m.world->signal(SIGTERM);  // it ends the mission and writes its report
      sample();
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    if (g_stop) break;
    const test::MissionRun run = test::finishMission(m);
    std::string why = problems(run.report, r.faulty);
    auto& first = first_peak.emplace(r.scenario.substr(0, r.scenario.find(' ')), std::make_pair(world_peak, agent_peak))
                      .first->second;
    if (world_peak > first.first * 5 / 4 || agent_peak > first.second * 5 / 4) {
      why += "peak RSS grew over the first round of this scenario; ";
    }
    std::set<std::string> left;
    for (const std::string& f : shmFiles()) {
      if (!shm_before.count(f)) left.insert(f);
    }
    if (!left.empty()) why += std::to_string(left.size()) + " files left in /dev/shm; ";
    const double sep = run.report.is_object() && run.report["min_separation_m"].is_number()
                           ? run.report["min_separation_m"].get<double>()
                           : -1.0;
    std::printf("%-5d %-22s %-9s %-22s %-8.2f %-10.1f %-10.1f %s\n", rounds, r.scenario.c_str(), r.clock.c_str(),
                r.fault.c_str(), sep, world_peak / 1024.0, agent_peak / 1024.0, why.empty() ? "ok" : why.c_str());
    std::fflush(stdout);
    if (!why.empty()) {
      ++failed;
      fs::copy(run.out_dir, work + "/failed-round-" + std::to_string(rounds), fs::copy_options::recursive);
    }
  }
  std::printf("soak: %d rounds in %.1f min, %d failed%s\n", rounds, minutes, failed,
              failed > 0 ? (", outputs kept in " + work).c_str() : "");
  if (failed == 0) fs::remove_all(work);
  return failed == 0 ? 0 : 1;
}
