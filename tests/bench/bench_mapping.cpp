// Perception benchmarks (run, never asserted): the per-scan map update of one agent flying through the default
// forest at 1.5 m/s, on scans cast by the world's own lidar (16 x 360 rays, 30 m range). One iteration = one
// scan; the counters are medians over the flight of each stage and the maps' memory at the end. scan_ms is a
// scan's own cost; the distance field (esdf_ms) is computed when the planner asks, here after every scan.
// Target (issue [4]): local map + distance field <= 10 ms median per scan.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "agent/mapping/perception.hpp"
#include "common/scenario/scenario.hpp"
#include "simulator/physics/physics_world.hpp"
#include "simulator/sensors/lidar.hpp"

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Arg: near-ray thinning (mapping.near_ray_thinning) on (1, the default) or off (0).
void BM_PerceptionScanForest(benchmark::State& state) {
  swarm::Scenario sc = swarm::loadScenarioFile(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml");
  sc.planner.mapping.near_ray_thinning = state.range(0) != 0;
  swarm::sim::PhysicsWorld physics(sc);
  swarm::sim::Lidar lidar(sc.world.lidar, physics.space());
  swarm::Rng rng(1);
  // The flight: agent 2's straight line through the forest at 1 m height, one scan per 0.15 m (10 Hz).
  std::vector<swarm::LidarScanData> scans;
  for (double x = 0; x <= 40; x += 0.15) {
    scans.emplace_back();
    lidar.scan({x, 0.0, 1.05}, Eigen::Quaterniond::Identity(), physics.vehicleGeom(1), rng, scans.back());
  }
  auto perception = std::make_unique<swarm::mapping::Perception>(sc.planner.mapping, sc.planner.grid_cell,
                                                                 sc.bounds.min, sc.bounds.max, sc.vehicle.radius);
  std::vector<double> filter, carve, field, local, octomap, grid, scan, total, returns;
  std::size_t i = 0;
  for (auto _ : state) {
    if (i == scans.size()) {  // the flight is over: start a new agent
      state.PauseTiming();
      perception = std::make_unique<swarm::mapping::Perception>(sc.planner.mapping, sc.planner.grid_cell, sc.bounds.min,
                                                                sc.bounds.max, sc.vehicle.radius);
      i = 0;
      state.ResumeTiming();
    }
    const swarm::mapping::ScanUpdate u = perception->integrate(scans[i++], {});
    // The distance field is computed on demand (a replan asks for it); here after every scan, as if each
    // were followed by a replan: the worst case.
    const double computed_ms = perception->field().computeMs();
    perception->clearance().refreshField();
    const double field_ms = perception->field().computeMs() - computed_ms;
    filter.push_back(u.filter_ms);
    carve.push_back(u.carve_ms);
    field.push_back(field_ms);
    local.push_back(u.localMs() + field_ms);
    octomap.push_back(u.octomap_ms);
    grid.push_back(u.grid_ms);
    scan.push_back(u.totalMs());
    total.push_back(u.totalMs() + field_ms);
    returns.push_back(u.returns);
  }
  state.counters["filter_ms"] = median(filter);
  state.counters["carve_ms"] = median(carve);
  state.counters["esdf_ms"] = median(field);
  state.counters["local+esdf_ms"] = median(local);
  state.counters["octomap_ms"] = median(octomap);
  state.counters["grid2d_ms"] = median(grid);
  state.counters["scan_ms"] = median(scan);  // without the distance field
  state.counters["total_ms"] = median(total);
  state.counters["returns"] = median(returns);
  state.counters["memory_MB"] = static_cast<double>(perception->memoryBytes()) / 1e6;
}
BENCHMARK(BM_PerceptionScanForest)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(267);

}  // namespace

BENCHMARK_MAIN();
