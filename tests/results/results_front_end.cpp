// The paper's front-end comparison (Fig. 7): three vehicles plan one-shot from the same starts to the same goals
// on the same static, known map (44 x 24 m, 1 m grid cells, a random forest per seed; r_thr 5 m), in priority
// order, each seeing the paths of the vehicles before it:
//   plain     the paper's baseline, a plain RRT with no path checks (planner.front_end: plain);
//   priority  Alg. 1: RRT* with the priority rules (planner.front_end: priority);
//   ompl_rrt, ompl_rrtstar  OMPL's RRT (first solution) and RRT* (for the same budget as ours), each vehicle on its
//             own: the outside reference for search time and path length.
// Per vehicle: search time, path length, solved. Per seed and mode: crossings with higher-priority paths inside
// the r_thr circle around the vehicle (what Alg. 1 rules out), crossings anywhere, and the smallest distance
// between a vehicle's path and a higher-priority path inside that circle. Writes JSON (--out); scripts/results.py makes
// the tables and the figure from it.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>

#include "agent/front_end/priority_planner.hpp"
#include "tests/agent/front_end_maps.hpp"
#include "tests/support/ompl_reference.hpp"

namespace {

using swarm::front_end::Path2D;
using swarm::front_end::Segment;

const Eigen::Vector2d kLo(-2, -12), kHi(42, 12);
const std::vector<Eigen::Vector2d> kStarts = {{0, -2}, {0, 0}, {0, 2}};
const std::vector<Eigen::Vector2d> kGoals = {{40, 4}, {40, 0}, {40, -4}};

std::unique_ptr<swarm::test::KnownMap> forestMap(std::uint64_t seed, int trees) {
  swarm::ForestSpec f;
  f.count = trees;
  f.min = {4, -10};
  f.max = {38, 10};
  swarm::Bounds b;
  b.min = {kLo.x(), kLo.y(), 0};
  b.max = {kHi.x(), kHi.y(), 5};
  std::vector<swarm::AgentSpec> agents(kStarts.size());
  for (std::size_t i = 0; i < agents.size(); ++i) {
    agents[i].start = {kStarts[i].x(), kStarts[i].y(), 1};
    agents[i].goal = {kGoals[i].x(), kGoals[i].y(), 1};
  }
  return std::make_unique<swarm::test::KnownMap>(kLo, kHi, 1.0, 0.5,
                                                 swarm::generateForest(f, seed, b, agents, "results_front_end"));
}

std::vector<Segment> segments(const Path2D& p) {
  std::vector<Segment> s;
  for (std::size_t i = 0; i + 1 < p.size(); ++i) s.push_back({p[i], p[i + 1]});
  return s;
}

struct Vehicle {
  bool solved = false;
  double ms = 0.0;
  Path2D path;
};

nlohmann::json judge(const std::vector<Vehicle>& v, double r_thr) {
  int inside = 0, anywhere = 0;
  double closest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < v.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (!v[i].solved || !v[j].solved) continue;
      const auto own = swarm::front_end::clipToCircle(v[i].path, kStarts[i], r_thr);
      const auto higher = swarm::front_end::clipToCircle(v[j].path, kStarts[i], r_thr);
      inside += swarm::front_end::crosses(own, higher, 0.0);
      anywhere += swarm::front_end::crosses(segments(v[i].path), segments(v[j].path), 0.0);
      for (const Segment& a : own) {
        for (const Segment& b : higher) closest = std::min(closest, swarm::front_end::segmentDistance(a, b));
      }
    }
  }
  nlohmann::json vehicles = nlohmann::json::array();
  for (const Vehicle& x : v) {
    nlohmann::json path = nlohmann::json::array();
    for (const Eigen::Vector2d& p : x.path) path.push_back({p.x(), p.y()});
    vehicles.push_back({{"solved", x.solved},
                        {"time_ms", x.ms},
                        {"length_m", x.solved ? swarm::front_end::pathLength(x.path) : 0.0},
                        {"path", path}});
  }
  return {{"vehicles", vehicles},
          {"crossings_inside_r_thr", inside},
          {"crossings_anywhere", anywhere},
          {"min_distance_inside_r_thr_m", std::isfinite(closest) ? closest : -1.0}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("The paper's front-end comparison (Fig. 7): plain RRT, priority-based RRT, OMPL RRT and RRT*");
  int seeds = 100, trees = 40;
  std::string out;
  app.add_option("--seeds", seeds, "forests (seeds 1..N)")->check(CLI::Range(1, 100000));
  app.add_option("--trees", trees, "trunks per forest")->check(CLI::Range(0, 400));
  app.add_option("--out", out, "JSON file to write")->required();
  CLI11_PARSE(app, argc, argv);

  swarm::config::PlannerParams params;  // the mission defaults, on the paper's 1 m grid
  params.grid_cell = 1.0;
  const double ompl_seconds = params.frontend_budget_ms / 1000.0;
  nlohmann::json runs = nlohmann::json::array();
  nlohmann::json obstacles = nlohmann::json::array();  // of the first forest in `runs` (the figure's)
  int skipped = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto map = forestMap(static_cast<std::uint64_t>(seed), trees);
    bool solvable = true;
    for (std::size_t i = 0; i < kStarts.size(); ++i) solvable = solvable && map->reachable(kStarts[i], kGoals[i]);
    if (!solvable) {
      ++skipped;
      continue;
    }
    nlohmann::json run = {{"seed", seed}};
    for (const char* mode : {"plain", "priority"}) {
      params.front_end = mode;
      std::vector<swarm::front_end::PeerPath> peers;
      std::vector<Vehicle> v;
      for (std::size_t i = 0; i < kStarts.size(); ++i) {
        const auto id = static_cast<std::uint32_t>(i + 1);
        swarm::front_end::PriorityPlanner planner(params, swarm::Rng::seedOf(static_cast<std::uint64_t>(seed), id));
        const auto t0 = std::chrono::steady_clock::now();
        const swarm::front_end::PriorityDecision d =
            planner.plan(map->clearance, id, static_cast<int>(id), kStarts[i], kGoals[i], peers, 0.0);
        Vehicle x;
        x.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        x.solved = d.plan.status == swarm::front_end::PlanStatus::kSolved;
        x.path = d.plan.path;
        v.push_back(x);
        if (x.solved) peers.push_back({id, static_cast<int>(id), kStarts[i], x.path, 1});
      }
      run[mode] = judge(v, params.r_thr);
    }
    for (const auto& [name, planner] :
         {std::pair<const char*, swarm::test::OmplPlanner>{"ompl_rrt", swarm::test::OmplPlanner::kRrt},
          {"ompl_rrtstar", swarm::test::OmplPlanner::kRrtStar}}) {
      std::vector<Vehicle> v;
      for (std::size_t i = 0; i < kStarts.size(); ++i) {
        const bool star = planner == swarm::test::OmplPlanner::kRrtStar;
        const swarm::test::OmplResult r =
            swarm::test::solveOmpl(map->clearance, kLo, kHi, kStarts[i], kGoals[i], planner, star ? ompl_seconds : 1.0,
                                   static_cast<unsigned>(seed * 10 + static_cast<int>(i)));
        v.push_back({r.solved, r.time_ms, r.path});
      }
      run[name] = judge(v, params.r_thr);
    }
    if (runs.empty()) {
      for (const swarm::Obstacle& o : map->obstacles) {
        obstacles.push_back({{"x", o.center.x()}, {"y", o.center.y()}, {"radius", o.radius}});
      }
    }
    runs.push_back(run);
    std::fprintf(stderr, "\rfront end: forest %d of %d", seed, seeds);
  }
  std::fprintf(stderr, "\n");
  nlohmann::json starts = nlohmann::json::array(), goals = nlohmann::json::array();
  for (std::size_t i = 0; i < kStarts.size(); ++i) {
    starts.push_back({kStarts[i].x(), kStarts[i].y()});
    goals.push_back({kGoals[i].x(), kGoals[i].y()});
  }
  const nlohmann::json doc = {{"map",
                               {{"min", {kLo.x(), kLo.y()}},
                                {"max", {kHi.x(), kHi.y()}},
                                {"cell_m", 1.0},
                                {"inflation_m", 0.5},
                                {"trees", trees}}},
                              {"starts", starts},
                              {"goals", goals},
                              {"r_thr_m", params.r_thr},
                              {"budget_ms", params.frontend_budget_ms},
                              {"ompl_rrtstar_s", ompl_seconds},
                              {"unsolvable_forests", skipped},
                              {"first_forest_obstacles", obstacles},
                              {"runs", runs}};
  std::ofstream f(out);
  f << doc.dump(1) << "\n";
  if (!f) {
    std::fprintf(stderr, "results_front_end: cannot write %s\n", out.c_str());
    return 2;
  }
  return 0;
}
