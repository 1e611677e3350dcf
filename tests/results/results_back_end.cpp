// The paper's back-end comparison (Table 1, Fig. 8): `usenko` (Usenko et al. 2017, no reciprocal term) against
// `proposed` (with Q_c, eq. 11) on the same problems. Each scenario flies whole, in one process and in lockstep
// (tests/support/in_process_mission: the world's physics and lidar, every agent's core), with the front end
// frozen: every vehicle flies one fixed guidance path (the scenario's `guidance:`), so that both back ends
// optimise the same problem. Two sets of guidance paths per scenario:
//   priority  what priority-based RRT finds one-shot on the true map, in priority order (the paper's set-up);
//   straight  the straight line start to goal (the guidance gives no separation at all).
// A clean baseline for both modes: no emergency brake, no separation check on new trajectories, no peer
// margin (Q_c alone keeps vehicles apart in `proposed`; nothing does in `usenko`).
// Per replan: the optimiser's wall time, the whole replan's CPU time, every cost term at the result. Per vehicle:
// mean speed in flight. Per run: min separation, collisions (a run ends at its first), success. Writes JSON.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>

#include "agent/front_end/priority_planner.hpp"
#include "common/log/log.hpp"
#include "tests/agent/front_end_maps.hpp"
#include "tests/support/in_process_mission.hpp"

namespace {

nlohmann::json stats(std::vector<double> v) {
  if (v.empty()) return {{"count", 0}};
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  const auto at = [&](double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)]; };
  return {{"count", v.size()},
          {"mean", sum / static_cast<double>(v.size())},
          {"median", at(0.5)},
          {"p99", at(0.99)},
          {"max", v.back()}};
}

// Priority-based RRT one-shot on the true map (obstacles as the lidar would map them), in priority order, with
// the rules' reach (r_thr, d_che) unbounded: one-shot from the starts, where the vehicles are far apart, the
// local rules would check nothing; these are the paths they leave once the vehicles have come close.
std::vector<std::vector<Eigen::Vector2d>> priorityGuidance(swarm::Scenario sc) {
  sc.planner.r_thr = 1e3;
  sc.planner.d_che = 1e3;
  const double inflation = sc.vehicle.radius + sc.planner.mapping.inflation_margin;
  swarm::test::KnownMap map(sc.bounds.min.head<2>(), sc.bounds.max.head<2>(), sc.planner.grid_cell, inflation,
                            sc.obstacles);
  std::vector<std::size_t> order(sc.agents.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return swarm::front_end::higherPriority(sc.agents[a].priority, sc.agents[a].id, sc.agents[b].priority,
                                            sc.agents[b].id);
  });
  std::vector<swarm::front_end::PeerPath> peers;
  std::vector<std::vector<Eigen::Vector2d>> waypoints(sc.agents.size());
  for (std::size_t i : order) {
    const swarm::AgentSpec& a = sc.agents[i];
    swarm::front_end::PriorityPlanner planner(sc.planner, swarm::Rng::seedOf(sc.seed, a.id));
    const swarm::front_end::PriorityDecision d =
        planner.plan(map.clearance, a.id, a.priority, a.start.head<2>(), a.goal.head<2>(), peers, 0.0);
    if (d.plan.status != swarm::front_end::PlanStatus::kSolved) {
      throw std::runtime_error(sc.name + ": no guidance path for agent " + std::to_string(a.id) + ": " + d.reason);
    }
    peers.push_back({a.id, a.priority, a.start.head<2>(), d.plan.path, 1});
    waypoints[i].assign(d.plan.path.begin() + 1, d.plan.path.end() - 1);
  }
  return waypoints;
}

nlohmann::json fly(swarm::Scenario sc, const std::string& mode, const std::string& guidance, double timeout) {
  sc.planner.back_end = mode;
  sc.planner.emergency_distance = 0.0;
  sc.planner.optimizer.peer_check = false;
  sc.planner.optimizer.peer_margin = 0.0;
  const auto waypoints =
      guidance == "priority" ? priorityGuidance(sc) : std::vector<std::vector<Eigen::Vector2d>>(sc.agents.size());
  for (std::size_t i = 0; i < sc.agents.size(); ++i) sc.agents[i].guidance = waypoints[i];

  struct PerAgent {
    std::vector<double> optimizer_ms, replan_ms, speed;
    double last = -1.0;
  };
  std::map<std::uint32_t, PerAgent> per;
  std::array<std::vector<double>, 5> terms;
  std::vector<double> total;
  nlohmann::json tracks = nlohmann::json::object();
  const swarm::test::InProcessResult r = swarm::test::flyInProcess(
      sc, timeout,
      [&](const swarm::agent::AgentCore& core, const swarm::agent::TickInput& in, const swarm::agent::TickOutput&) {
        PerAgent& a = per[core.id()];
        if (core.state() == swarm::agent::MissionState::kFlying) a.speed.push_back(in.own.velocity.norm());
        if (in.tick % 10 == 0) {
          tracks[std::to_string(core.id())].push_back(
              {in.time, in.own.position.x(), in.own.position.y(), in.own.position.z(), in.own.velocity.norm()});
        }
        const swarm::planning::AgentPlanner* p = core.planner();
        if (p == nullptr || p->lastBackEnd().time != in.time || a.last == in.time) return;
        a.last = in.time;
        const swarm::back_end::OptimizationResult& o = p->lastBackEnd().result.optimization;
        a.optimizer_ms.push_back(o.time_ms);
        a.replan_ms.push_back(p->lastBackEnd().cpu_ms);
        double sum = 0;
        for (std::size_t k = 0; k < 5; ++k) {
          terms[k].push_back(o.terms[k]);
          sum += o.terms[k];
        }
        total.push_back(sum);
      });
  nlohmann::json agents = nlohmann::json::array();
  for (std::size_t i = 0; i < sc.agents.size(); ++i) {
    PerAgent& a = per[sc.agents[i].id];
    double mean_speed = 0;
    for (double v : a.speed) mean_speed += v / static_cast<double>(std::max<std::size_t>(1, a.speed.size()));
    nlohmann::json path = nlohmann::json::array({{sc.agents[i].start.x(), sc.agents[i].start.y()}});
    for (const Eigen::Vector2d& w : *sc.agents[i].guidance) path.push_back({w.x(), w.y()});
    path.push_back({sc.agents[i].goal.x(), sc.agents[i].goal.y()});
    agents.push_back({{"id", sc.agents[i].id},
                      {"optimizer_ms", stats(a.optimizer_ms)},
                      {"replan_ms", stats(a.replan_ms)},
                      {"mean_speed_mps", mean_speed},
                      {"path_length_m", r.path_length[i]},
                      {"guidance", path}});
  }
  static const char* names[] = {"Q_s", "Q_o", "Q_c", "Q_q", "Q_l"};
  nlohmann::json term_stats;
  for (std::size_t k = 0; k < 5; ++k) term_stats[names[k]] = stats(terms[k]);
  nlohmann::json obstacles = nlohmann::json::array();
  for (const swarm::Obstacle& o : sc.obstacles) {
    obstacles.push_back({{"x", o.center.x()}, {"y", o.center.y()}, {"radius", o.radius}});
  }
  return {{"scenario", sc.name},
          {"mode", mode},
          {"guidance", guidance},
          {"success", r.all_reached && r.collisions == 0},
          {"collisions", r.collisions},
          {"min_separation_m", r.min_separation},
          {"sim_time_s", r.sim_time},
          {"d_uav_m", sc.planner.d_uav},
          {"cost_terms", term_stats},
          {"total_cost", stats(total)},
          {"agents", agents},
          {"obstacles", obstacles},
          {"tracks", tracks}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("The paper's back-end comparison (Table 1): usenko against proposed on frozen guidance paths");
  std::vector<std::string> scenarios;
  std::string out;
  double timeout = 90.0;
  app.add_option("--scenario", scenarios, "scenario files (repeat)")->required()->check(CLI::ExistingFile);
  app.add_option("--timeout", timeout, "sim time limit per run [s]")->check(CLI::Range(1.0, 3600.0));
  app.add_option("--out", out, "JSON file to write")->required();
  CLI11_PARSE(app, argc, argv);
  swarm::log::init("results_back_end", "warn");
  nlohmann::json runs = nlohmann::json::array();
  try {
    for (const std::string& file : scenarios) {
      const swarm::Scenario sc = swarm::loadScenarioFile(file);
      for (const char* guidance : {"priority", "straight"}) {
        for (const char* mode : {"usenko", "proposed"}) {
          std::fprintf(stderr, "back end: %s, %s guidance, %s\n", sc.name.c_str(), guidance, mode);
          runs.push_back(fly(sc, mode, guidance, timeout));
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "results_back_end: %s\n", e.what());
    return 2;
  }
  std::ofstream f(out);
  f << nlohmann::json{{"runs", runs}}.dump(1) << "\n";
  if (!f) {
    std::fprintf(stderr, "results_back_end: cannot write %s\n", out.c_str());
    return 2;
  }
  return 0;
}
