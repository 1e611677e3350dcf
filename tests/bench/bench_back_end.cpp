// Back-end benchmarks (run, never asserted): one BsplineOptimizer::optimize() per iteration on 200 fixed random
// variations of a forest-like replanning problem: a 7-segment horizon (12 control points, 6 fixed, dt 0.5 s,
// 10 samples per segment), the initial spline a straight line at 1.5 m/s, two trunks near the line after 2 s
// (through it now and then) and four more at least 1 m to the side, and two peers passing close (one head-on, one
// crossing) at times inside the optimised part. Counters: median and p90 wall time [ms], median and p90 evaluations,
// the share of results clear of the trunks (>= safe_clearance) and of the peers (>= d_uav, over a fine grid), the
// median cost ratio. Target: <= 1 ms median with Q_c and two peers. The paper (i5-8500): 6.63 ms proposed, 4.57 ms
// Usenko. The term benchmarks time one term() call with its gradient; term() sets up the problem each call (the peers'
// positions at the samples etc.), which BM_Setup (Q_s alone, a handful of flops) shows.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "agent/back_end/bspline_optimizer.hpp"
#include "common/core/random.hpp"

namespace {

using swarm::UniformBSpline;
using swarm::back_end::BsplineOptimizer;
using swarm::back_end::CostTerm;
using swarm::back_end::OptimizationProblem;
using swarm::back_end::OptimizationResult;
using swarm::back_end::OptimizerLimits;
using swarm::back_end::PeerTrajectory;
using swarm::back_end::Solver;

constexpr double kDt = 0.5;     // knot interval [s]
constexpr double kSpeed = 1.5;  // [m/s]
constexpr int kVariations = 200;

// Control points of an order-6 spline following a + v t from t0 on (see tests/agent/test_back_end.cpp).
UniformBSpline lineSpline(const Eigen::Vector3d& a, const Eigen::Vector3d& v, double t0, int n) {
  std::vector<Eigen::Vector3d> pts;
  for (int j = 0; j < n; ++j) pts.push_back(a + v * (t0 + (j - 2) * kDt));
  return UniformBSpline(pts, 6, t0, kDt);
}

struct Trunk {
  double x, y, radius;  // vertical cylinder [m]
};

swarm::back_end::DistanceFunction forest(std::vector<Trunk> trunks) {
  return [trunks](const Eigen::Vector3d& p, Eigen::Vector3d* grad) {
    double best = p.z();  // the floor
    Eigen::Vector3d g(0, 0, 1);
    for (const Trunk& c : trunks) {
      const double dx = p.x() - c.x, dy = p.y() - c.y;
      const double rho = std::sqrt(dx * dx + dy * dy);
      if (rho - c.radius < best && rho > 1e-12) {
        best = rho - c.radius;
        g = Eigen::Vector3d(dx / rho, dy / rho, 0);
      }
    }
    if (grad) *grad = g;
    return std::min(best, 5.0);  // saturates far away, like the distance field
  };
}

OptimizationProblem variation(std::uint64_t seed) {
  swarm::Rng rng(seed);
  const double heading = rng.uniform(-M_PI, M_PI);
  const Eigen::Vector3d dir(std::cos(heading), std::sin(heading), 0);
  const Eigen::Vector3d side(-dir.y(), dir.x(), 0);
  const Eigen::Vector3d start(rng.uniform(-5, 5), rng.uniform(-5, 5), 1.5);
  OptimizationProblem pr;
  pr.initial = lineSpline(start, kSpeed * dir, 0.0, 12);  // t in [0, 3.5] s, free part from 0.5 s
  pr.fixed = 6;
  pr.end_position = start + kSpeed * dir * pr.initial.endTime();
  pr.end_velocity = kSpeed * dir;
  const auto own = [&](double t) { return Eigen::Vector3d(start + kSpeed * dir * t); };
  std::vector<Trunk> trunks;
  // The fixed points pin the spline up to ~1.5 s (segment 2 still hangs on P_6 with weights <= 26/120), so
  // what the optimiser can avoid starts after that: the two trunks on the line from 2 s on, the others at
  // least 1 m to the side (the committed part is clear, as the previous replan left it).
  for (int i = 0; i < 2; ++i) {
    const Eigen::Vector3d c = own(rng.uniform(2.0, 3.3)) + rng.uniform(-0.6, 0.6) * side;
    trunks.push_back({c.x(), c.y(), rng.uniform(0.2, 0.4)});
  }
  for (int i = 0; i < 4; ++i) {
    const double lateral = rng.uniform(1.0, 4.0) * (rng.uniform01() < 0.5 ? 1 : -1);
    const Eigen::Vector3d c = own(rng.uniform(-1, 5)) + (lateral + (lateral > 0 ? 0.4 : -0.4)) * side;
    trunks.push_back({c.x(), c.y(), rng.uniform(0.2, 0.4)});
  }
  pr.distance = forest(trunks);
  // Peers meet the line at t_m, off it by a few tens of cm; their shared splines cover [-1, 6.5] s.
  const double tm_head = rng.uniform(2.0, 3.2), tm_cross = rng.uniform(2.0, 3.2);
  const Eigen::Vector3d head_meet =
      own(tm_head) + rng.uniform(-0.4, 0.4) * side + Eigen::Vector3d(0, 0, rng.uniform(-0.2, 0.2));
  const double angle = heading + rng.uniform(M_PI / 3, 2 * M_PI / 3) * (rng.uniform01() < 0.5 ? 1 : -1);
  const Eigen::Vector3d cross_dir(std::cos(angle), std::sin(angle), 0);
  const Eigen::Vector3d cross_meet = own(tm_cross) + rng.uniform(-0.4, 0.4) * dir;
  PeerTrajectory head, cross;
  head.id = 2;
  head.spline = lineSpline(head_meet - (-kSpeed * dir) * tm_head, -kSpeed * dir, -1.0, 20);
  cross.id = 3;
  cross.spline = lineSpline(cross_meet - kSpeed * cross_dir * tm_cross, kSpeed * cross_dir, -1.0, 20);
  pr.peers = {head, cross};
  return pr;
}

const std::vector<OptimizationProblem>& problems() {
  static const std::vector<OptimizationProblem> all = [] {
    std::vector<OptimizationProblem> v;
    for (std::uint64_t s = 1; s <= kVariations; ++s) v.push_back(variation(s));
    return v;
  }();
  return all;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

// Minimum distance [m] to any peer over a 2 ms grid.
double peerClearance(const OptimizationProblem& pr, const UniformBSpline& s) {
  double d = 1e9;
  for (double t = s.startTime(); t <= s.endTime(); t += 0.002) {
    for (const PeerTrajectory& p : pr.peers) d = std::min(d, (s.evaluate(t) - p.spline.evaluate(t)).norm());
  }
  return d;
}

// Arguments: mode 0 = proposed (lambda_c = 1000, the default), 1 = usenko, 2 = proposed with lambda_c = 10
// (too weak against the other terms: fewer results keep apart); solver
// 0 = L-BFGS, 1 = MMA. "apart" counts results whose fine-grid distance to both peers is >= 0.95 d_uav: the
// penalty is zero from D on, so its optimum sits on D and the minimum between samples dips a little below.
void BM_Optimize(benchmark::State& state) {
  const int mode = static_cast<int>(state.range(0));
  OptimizerLimits limits;
  limits.reciprocal = mode != 1;
  if (mode == 2) limits.lambda_c = 10.0;
  const swarm::config::BackEndParams params;
  BsplineOptimizer opt(params, limits);
  opt.setSolver(state.range(1) == 0 ? Solver::kLbfgs : Solver::kMma);
  std::vector<double> ms, evals, ratio;
  int clear = 0, apart = 0, runs = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const OptimizationProblem& pr = problems()[i++ % problems().size()];
    const auto t0 = std::chrono::steady_clock::now();
    const OptimizationResult r = opt.optimize(pr);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    state.PauseTiming();
    evals.push_back(r.evaluations);
    ratio.push_back(r.cost / r.initial_cost);
    ++runs;
    clear += r.min_obstacle_distance >= params.safe_clearance;
    apart += peerClearance(pr, r.spline) >= 0.95 * limits.d_uav;
    state.ResumeTiming();
  }
  state.counters["median_ms"] = quantile(ms, 0.5);
  state.counters["p90_ms"] = quantile(ms, 0.9);
  state.counters["median_evals"] = quantile(evals, 0.5);
  state.counters["p90_evals"] = quantile(evals, 0.9);
  state.counters["clear"] = runs ? static_cast<double>(clear) / runs : 0.0;
  state.counters["apart"] = runs ? static_cast<double>(apart) / runs : 0.0;
  state.counters["cost_ratio"] = quantile(ratio, 0.5);
  const char* modes[] = {"proposed", "usenko", "proposed, lambda_c 10"};
  state.SetLabel(std::string(modes[mode]) + (state.range(1) == 0 ? ", L-BFGS" : ", MMA"));
}
BENCHMARK(BM_Optimize)->ArgsProduct({{0, 1, 2}, {0, 1}})->Iterations(kVariations)->Unit(benchmark::kMillisecond);

// One term with its gradient at the initial control points, over the variations.
void BM_Term(benchmark::State& state) {
  const auto which = static_cast<CostTerm>(state.range(0));
  const BsplineOptimizer opt(swarm::config::BackEndParams{}, OptimizerLimits{});
  std::vector<Eigen::Vector3d> grad;
  std::size_t i = 0;
  for (auto _ : state) {
    const OptimizationProblem& pr = problems()[i++ % problems().size()];
    benchmark::DoNotOptimize(opt.term(which, pr, pr.initial.controlPoints(), &grad));
  }
  static const char* names[] = {"Q_s (= setup)", "Q_o", "Q_c", "Q_q", "Q_l"};
  state.SetLabel(names[state.range(0)]);
}
BENCHMARK(BM_Term)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

void BM_Total(benchmark::State& state) {
  const BsplineOptimizer opt(swarm::config::BackEndParams{}, OptimizerLimits{});
  std::vector<Eigen::Vector3d> grad;
  std::size_t i = 0;
  for (auto _ : state) {
    const OptimizationProblem& pr = problems()[i++ % problems().size()];
    benchmark::DoNotOptimize(opt.total(pr, pr.initial.controlPoints(), &grad));
  }
  state.SetLabel("all terms, proposed");
}
BENCHMARK(BM_Total)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
