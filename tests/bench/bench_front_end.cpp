// Front-end benchmarks (run, never asserted) against OMPL on the paper-like map: 44 x 24 m, 1 m cells, a random
// forest of 40 trunks (tests/agent/front_end_maps.hpp), start (0, 0), goal (40, 0), over the solvable ones of 40
// fixed forests. OMPL plans on the same grid with the same state and motion validity (our Clearance), so only
// the planners differ. Counters: median solve time [ms], median path length [m], success rate.
// Targets (issue [5]): plain <= OMPL RRT's median; priority mode with two higher-priority paths <= 1 ms median;
// path length within 5 % of OMPL RRT* given the same time.
#include <benchmark/benchmark.h>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include <algorithm>
#include <chrono>

#include "agent/front_end/priority_planner.hpp"
#include "tests/agent/front_end_maps.hpp"

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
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

class GridMotionValidator : public ob::MotionValidator {
 public:
  GridMotionValidator(const ob::SpaceInformationPtr& si, const swarm::mapping::Clearance& c)
      : ob::MotionValidator(si), c_(c) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const auto* x = a->as<ob::RealVectorStateSpace::StateType>();
    const auto* y = b->as<ob::RealVectorStateSpace::StateType>();
    return c_.segmentFree2D({x->values[0], x->values[1]}, {y->values[0], y->values[1]});
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>&) const override {
    return checkMotion(a, b);
  }

 private:
  const swarm::mapping::Clearance& c_;
};

// One OMPL planning problem on `map`; `kind` 0 = RRT, 1 = RRTConnect, 2 = RRT* (first solution), 3 = RRT* for
// `seconds`. Returns the time [ms] and the path length, or a negative length when unsolved.
std::pair<double, double> solveOmpl(const swarm::test::KnownMap& map, int kind, double seconds) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds b(2);
  b.setLow(0, -2);
  b.setHigh(0, 42);
  b.setLow(1, -12);
  b.setHigh(1, 12);
  space->setBounds(b);
  og::SimpleSetup ss(space);
  const swarm::mapping::Clearance& c = map.clearance;
  ss.setStateValidityChecker([&c](const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    return c.free2D({v->values[0], v->values[1]});
  });
  ss.getSpaceInformation()->setMotionValidator(std::make_shared<GridMotionValidator>(ss.getSpaceInformation(), c));
  ob::ScopedState<> start(space), goal(space);
  start[0] = 0;
  start[1] = 0;
  goal[0] = 40;
  goal[1] = 0;
  ss.setStartAndGoalStates(start, goal, 0.5);
  if (kind == 0) {
    auto p = std::make_shared<og::RRT>(ss.getSpaceInformation());
    p->setRange(3.0);
    p->setGoalBias(0.15);
    ss.setPlanner(p);
  } else if (kind == 1) {
    auto p = std::make_shared<og::RRTConnect>(ss.getSpaceInformation());
    p->setRange(3.0);
    ss.setPlanner(p);
  } else {
    auto p = std::make_shared<og::RRTstar>(ss.getSpaceInformation());
    p->setRange(3.0);
    p->setGoalBias(0.15);
    ss.setPlanner(p);
  }
  ss.setup();
  const auto t0 = std::chrono::steady_clock::now();
  ob::PlannerStatus st;
  if (kind == 2) {
    st = ss.solve(ob::plannerOrTerminationCondition(ob::timedPlannerTerminationCondition(0.2),
                                                    ob::exactSolnPlannerTerminationCondition(ss.getProblemDefinition())));
  } else {
    st = ss.solve(kind == 3 ? seconds : 1.0);
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (st != ob::PlannerStatus::EXACT_SOLUTION) return {ms, -1};
  return {ms, ss.getSolutionPath().length()};
}

void BM_Ompl(benchmark::State& state) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  const int kind = static_cast<int>(state.range(0));
  Tally t;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto [ms, len] = solveOmpl(*maps()[i++ % maps().size()], kind, 0.02);
    ++t.runs;
    t.ms.push_back(ms);
    if (len >= 0) {
      ++t.solved;
      t.length.push_back(len);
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
