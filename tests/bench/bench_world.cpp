// World server benchmarks (run, never asserted): one lidar scan on the default forest, and one control tick
// of the world (physics substeps + due scans) for 3, 16 and 64 hovering vehicles with lidar on.
// Targets (issue [2]): scan <= 1.5 ms; 3 vehicles >= 50x real time on one core.
#include <benchmark/benchmark.h>

#include "common/scenario/scenario.hpp"
#include "simulator/sensors/lidar.hpp"
#include "simulator/sim/world_sim.hpp"

namespace {

swarm::Scenario forest(int vehicles) {
  swarm::Scenario sc = swarm::loadScenarioFile(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml");
  // More vehicles: a grid of take-off points along the forest's west edge, 1 m apart.
  sc.agents.resize(static_cast<std::size_t>(vehicles));
  for (int i = 0; i < vehicles; ++i) {
    swarm::AgentSpec& a = sc.agents[static_cast<std::size_t>(i)];
    a.id = static_cast<std::uint32_t>(i + 1);
    a.start = Eigen::Vector3d(-1.5 + (i / 22) * 1.0, -11 + (i % 22) * 1.0, 1.0);
    a.goal = a.start + Eigen::Vector3d(40, 0, 0);
  }
  return sc;
}

void BM_LidarScanForest(benchmark::State& state) {
  const swarm::Scenario sc = forest(3);
  swarm::sim::PhysicsWorld physics(sc);
  swarm::sim::Lidar lidar(sc.world.lidar, physics.space());
  swarm::Rng rng(1);
  swarm::LidarScanData scan;
  const Eigen::Vector3d at(20, 0, 1.05);  // in the middle of the forest
  for (auto _ : state) {
    lidar.scan(at, Eigen::Quaterniond::Identity(), physics.vehicleGeom(0), rng, scan);
    benchmark::DoNotOptimize(scan.points.data());
  }
  state.counters["rays"] = static_cast<double>(scan.ranges.size());
  state.counters["returns"] = static_cast<double>(scan.points.size());
}
BENCHMARK(BM_LidarScanForest)->Unit(benchmark::kMillisecond);

void BM_WorldTick(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const swarm::Scenario sc = forest(n);
  swarm::sim::WorldSim world(sc);
  const double hover = sc.vehicle.hoverRotorSpeed();
  for (int i = 0; i < n; ++i) {
    const auto& a = sc.agents[static_cast<std::size_t>(i)];
    world.physics().teleport(static_cast<std::size_t>(i), a.start, Eigen::Quaterniond::Identity(),
                             Eigen::Vector3d::Zero(), hover);
    world.physics().setMode(static_cast<std::size_t>(i), swarm::VehicleMode::kFlying);
  }
  swarm::LidarScanData scan;
  std::int64_t ticks = 0;
  for (auto _ : state) {
    swarm::sim::VehicleCommand hovering;
    hovering.rotor_speed = {hover, hover, hover, hover};
    for (int i = 0; i < n; ++i) world.command(static_cast<std::size_t>(i), hovering);
    benchmark::DoNotOptimize(world.advance());
    if (world.scanDue()) {
      for (int i = 0; i < n; ++i) world.scan(static_cast<std::size_t>(i), scan);
    }
    ++ticks;
  }
  // One tick is 10 ms of sim time: real-time factor = 10 ms / time per tick.
  state.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(ticks) * world.dt(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldTick)->Arg(3)->Arg(16)->Arg(64)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
