// How well the swarm flies through dense unknown forests (run, never asserted): seeded forests of 20, 40, 70
// and 100 trunks over 30 x 24 m (radius 0.25-0.6 m), crossed by one vehicle and by four whose lines cross,
// each mission flown by swarm-launch in lockstep (the whole system: world, agents, DDS). Prints, per forest
// and fleet, the path efficiency (shortest reference path / flown, report.json), time to goal, mean speed
// against v_max, collisions and the smallest separation, and writes every run's numbers to
// out/bench_forest/results.json.
//   bench_forest [--seeds N] [--trunks 20,40,70,100] [--vehicles 1,4] [--jobs J] [--planner YAML] [--out DIR]
// --planner adds a `planner:` section (e.g. "{grid_cell_m: 0.25}") to every scenario, for comparisons.
// Targets (issue [7]): one vehicle median efficiency >= 0.9 and worst >= 0.75; four vehicles median >= 0.8;
// no collision; every goal reached; mean speed >= 80 % of v_max.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common/core/process.hpp"
#include "common/core/random.hpp"

namespace {

namespace fs = std::filesystem;

constexpr double kVMax = 1.5;  // the planner's default v_max [m/s] (the "speed/vmax" column assumes it)

struct Run {
  int trunks = 0, vehicles = 0, seed = 0;
  std::string scenario, out;
  nlohmann::json report;
  int exit = -1;
};

std::vector<int> parseList(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::stoi(item));
  return out;
}

// One scenario: the forest across the middle, starts west of it, goals east of it.
std::string scenarioText(int trunks, int vehicles, int seed, const std::string& planner) {
  swarm::Rng rng(static_cast<std::uint64_t>(trunks * 1000 + vehicles * 100 + seed));
  std::ostringstream s;
  s << "name: forest-" << trunks << "-" << vehicles << "v-" << seed << "\n"
    << "seed: " << trunks * 1000 + vehicles * 100 + seed << "\n"
    << "world:\n"
    << "  bounds: {min: [-4, -12, 0], max: [38, 12, 5]}\n"
    << "  forest: {count: " << trunks << ", min: [2, -12], max: [32, 12], radius: [0.25, 0.6], height: [3, 5]}\n"
    << "agents:\n";
  if (vehicles == 1) {
    s << "  - {id: 1, priority: 1, start: [-2, " << rng.uniform(-6, 6) << ", 1.0], goal: [36, " << rng.uniform(-6, 6)
      << ", 1.0]}\n";
  } else {
    // Lanes 6 m apart; the goals are the lanes in reverse, so every pair of lines crosses.
    for (int i = 0; i < vehicles; ++i) {
      const double lane = -9.0 + 18.0 * i / std::max(1, vehicles - 1);
      s << "  - {id: " << i + 1 << ", priority: " << i + 1 << ", start: [-2, " << lane << ", 1.0], goal: [36, " << -lane
        << ", 1.0]}\n";
    }
  }
  s << "mission: {timeout_s: 180, goal_tolerance_m: 0.5}\n";
  if (!planner.empty()) s << "planner: " << planner << "\n";
  return s.str();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  return i + 1 < v.size() ? v[i] + (pos - static_cast<double>(i)) * (v[i + 1] - v[i]) : v[i];
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 5, jobs = 1;
  std::vector<int> trunk_counts = {20, 40, 70, 100}, fleets = {1, 4};
  std::string planner, out_dir = "out/bench_forest";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_forest: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--seeds")
      seeds = std::stoi(next());
    else if (a == "--trunks")
      trunk_counts = parseList(next());
    else if (a == "--vehicles")
      fleets = parseList(next());
    else if (a == "--jobs")
      jobs = std::max(1, std::stoi(next()));
    else if (a == "--planner")
      planner = next();
    else if (a == "--out")
      out_dir = next();
    else if (a.rfind("--benchmark", 0) == 0)
      continue;  // Google Benchmark flags from `scripts/swarm bench`
    else {
      std::fprintf(stderr, "bench_forest: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  const std::string launch = (fs::path(argv[0]).parent_path() / "swarm-launch").string();
  fs::create_directories(out_dir);
  std::vector<Run> runs;
  for (int v : fleets) {
    for (int n : trunk_counts) {
      for (int s = 1; s <= seeds; ++s) {
        Run r;
        r.trunks = n;
        r.vehicles = v;
        r.seed = s;
        r.out = out_dir + "/forest-" + std::to_string(n) + "-" + std::to_string(v) + "v-" + std::to_string(s);
        r.scenario = r.out + ".yaml";
        std::ofstream(r.scenario) << scenarioText(n, v, s, planner);
        runs.push_back(r);
      }
    }
  }
  // Lockstep runs replay exactly under any load, so several may share the machine.
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t next = 0, done = 0;
  std::vector<std::pair<std::unique_ptr<swarm::ChildProcess>, std::size_t>> active;
  while (done < runs.size()) {
    while (active.size() < static_cast<std::size_t>(jobs) && next < runs.size()) {
      swarm::ChildProcess::Options o;
      o.stdout_file = runs[next].out + ".log";
      active.emplace_back(
          std::make_unique<swarm::ChildProcess>(
              std::vector<std::string>{launch, runs[next].scenario, "--out", runs[next].out, "--no-plot"}, o),
          next);
      ++next;
    }
    for (auto it = active.begin(); it != active.end();) {
      const auto status = it->first->wait(std::chrono::milliseconds(100));
      if (!status) {
        ++it;
        continue;
      }
      Run& r = runs[it->second];
      r.exit = *status;
      std::ifstream in(r.out + "/report.json");
      if (in) r.report = nlohmann::json::parse(in, nullptr, false);
      ++done;
      std::fprintf(stderr, "[%zu/%zu] %s: exit %d (%.0f s)\n", done, runs.size(), r.scenario.c_str(), r.exit,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      it = active.erase(it);
    }
  }

  std::printf("\nForest benchmark: lockstep, %d seed(s) per row, speed against v_max = %.1f m/s\n", seeds, kVMax);
  std::printf("%8s %7s %5s %8s %10s %9s %9s %11s %10s %9s %8s\n", "trunks", "fleet", "runs", "success", "eff. med",
              "eff. min", "SPL", "t_goal med", "speed/vmax", "collis.", "min sep");
  nlohmann::json results = nlohmann::json::array();
  std::map<int, std::vector<double>> by_fleet;
  for (int v : fleets) {
    for (int n : trunk_counts) {
      std::vector<double> eff, spl, tgoal, speed;
      int ok = 0, count = 0, collisions = 0;
      double min_sep = 1e9;
      for (const Run& r : runs) {
        if (r.vehicles != v || r.trunks != n) continue;
        ++count;
        nlohmann::json row = {{"trunks", n}, {"vehicles", v}, {"seed", r.seed}, {"exit", r.exit}};
        if (r.report.is_object()) {
          ok += r.report.value("success", false) ? 1 : 0;
          collisions += r.report["collisions"].value("obstacle", 0) + r.report["collisions"].value("inter_agent", 0);
          if (r.report["min_separation_m"].is_number())
            min_sep = std::min(min_sep, r.report["min_separation_m"].get<double>());
          if (r.report["spl"].is_number()) spl.push_back(r.report["spl"].get<double>());
          for (const auto& a : r.report["agents"]) {
            // An agent that did not arrive counts as efficiency 0.
            eff.push_back(a["path_efficiency"].is_number() ? a["path_efficiency"].get<double>() : 0.0);
            by_fleet[v].push_back(eff.back());
            if (a["time_to_goal_s"].is_number()) tgoal.push_back(a["time_to_goal_s"].get<double>());
            if (a["mean_speed_mps"].is_number()) speed.push_back(a["mean_speed_mps"].get<double>() / kVMax);
          }
          row["report"] = r.report;
        }
        results.push_back(row);
      }
      char sep[32] = "-";
      if (min_sep < 1e9) std::snprintf(sep, sizeof sep, "%.2f", min_sep);
      std::printf("%8d %7d %5d %5d/%-2d %10.2f %9.2f %9.2f %9.1f s %10.2f %9d %8s\n", n, v, count, ok, count,
                  quantile(eff, 0.5), quantile(eff, 0.0), quantile(spl, 0.5), quantile(tgoal, 0.5),
                  quantile(speed, 0.5), collisions, sep);
    }
  }
  for (const auto& [v, e] : by_fleet) {
    std::printf("fleet %d: path efficiency over %zu vehicle runs: median %.2f, worst %.2f\n", v, e.size(),
                quantile(e, 0.5), quantile(e, 0.0));
  }
  std::ofstream(out_dir + "/results.json") << results.dump(1) << "\n";
  std::printf("runs in %s/ (scenario, report, logs); numbers in %s/results.json\n", out_dir.c_str(), out_dir.c_str());
  return 0;
}
