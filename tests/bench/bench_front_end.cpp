// Front-end benchmarks (run, never asserted) against OMPL on the paper-like map: 44 x 24 m, 1 m cells, a random
// forest of 40 trunks (tests/agent/front_end_maps.hpp), start (0, 0), goal (40, 0), over the solvable ones of 40
// fixed forests. OMPL plans on the same grid with the same state and motion validity (our Clearance), so only
// the planners differ. Counters: median solve time [ms], median path length [m], success rate.
// Targets (issue [5]): plain <= OMPL RRT's median; priority mode with two higher-priority paths <= 1 ms median;
// path length within 5 % of OMPL RRT* given the same time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "agent/front_end/priority_planner.hpp"
#include "tests/agent/front_end_maps.hpp"
#include "tests/support/ompl_reference.hpp"

namespace {

using swarm::front_end::Path2D;

const std::vector<std::unique_ptr<swarm::test::KnownMap>>& maps() {
  static const auto all = [] {
    std::vector<std::unique_ptr<swarm::test::KnownMap>> v;
    for (std::uint64_t s = 1; s <= 40; ++s) {
      auto m = swarm::test::paperForest(s, 40);
      if (m->reachable({0, 0}, {40, 0})) v.push_back(std::move(m));
    }
    return v;
  }();
  return all;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct Tally {
  std::vector<double> ms, length;
  int runs = 0, solved = 0;
  void report(benchmark::State& state) const {
    state.counters["median_ms"] = median(ms);
    state.counters["median_length_m"] = median(length);
    state.counters["success"] = runs ? static_cast<double>(solved) / runs : 0.0;
  }
};

void BM_Ompl(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  const swarm::test::OmplPlanner planner = kind == 0   ? swarm::test::OmplPlanner::kRrt
                                           : kind == 1 ? swarm::test::OmplPlanner::kRrtConnect
                                                       : swarm::test::OmplPlanner::kRrtStar;
  Tally t;
  std::size_t i = 0;
  for (auto _ : state) {
    const swarm::test::KnownMap& m = *maps()[i % maps().size()];
    const swarm::test::OmplResult r = swarm::test::solveOmpl(m.clearance, {-2, -12}, {42, 12}, {0, 0}, {40, 0}, planner,
                                                             kind == 3 ? 0.02 : 1.0, static_cast<unsigned>(++i));
    ++t.runs;
    t.ms.push_back(r.time_ms);
    if (r.solved) {
      ++t.solved;
      t.length.push_back(swarm::front_end::pathLength(r.path));
    }
  }
  t.report(state);
  state.SetLabel(kind == 0 ? "OMPL RRT" : kind == 1 ? "OMPL RRTConnect" : kind == 2 ? "OMPL RRT* first" : "OMPL RRT* 20 ms");
}
BENCHMARK(BM_Ompl)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(300);
// (RRT* to its first solution is not listed: OMPL 1.5's exact-solution stop does not end RRT*'s run.)
BENCHMARK(BM_Ompl)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(40);

// Ours: 0 = plain (RRT* to its first solution), 1 = priority mode with two higher-priority paths crossing the
// straight line inside r_thr, 2 = RRT* refined for 20 ms.
void BM_Skyswarm(benchmark::State& state) {
  const int kind = static_cast<int>(state.range(0));
  swarm::config::PlannerParams params;
  params.frontend_budget_ms = kind == 2 ? 20.0 : 50.0;
  if (kind == 2) params.rrt.refine_iterations = 10000000, params.rrt.max_iterations = 10000000;
  const std::vector<swarm::front_end::PeerPath> peers = {{1, 1, {3, -3}, {{3, -3}, {3, 1}}, 1},
                                                         {2, 2, {5, 3}, {{5, 3}, {5, -1}}, 1}};
  Tally t;
  std::size_t i = 0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const swarm::test::KnownMap& m = *maps()[i++ % maps().size()];
    swarm::front_end::PriorityPlanner planner(params, seed++);
    const auto t0 = std::chrono::steady_clock::now();
    const swarm::front_end::PriorityDecision d =
        planner.plan(m.clearance, 3, 3, {0, 0}, {40, 0}, kind == 1 ? peers : std::vector<swarm::front_end::PeerPath>{}, 0);
    t.ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    ++t.runs;
    if (d.plan.status == swarm::front_end::PlanStatus::kSolved && d.resolved) {
      ++t.solved;
      t.length.push_back(swarm::front_end::pathLength(d.plan.path));
    }
  }
  t.report(state);
  state.SetLabel(kind == 0 ? "skyswarm plain" : kind == 1 ? "skyswarm priority, 2 higher paths" : "skyswarm RRT* 20 ms");
}
BENCHMARK(BM_Skyswarm)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(300);
BENCHMARK(BM_Skyswarm)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(60);

}  // namespace

BENCHMARK_MAIN();
