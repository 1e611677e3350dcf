#pragma once
// The agent's perception (paper section 3.1), one object per agent, no DDS: every scan goes through the PCL
// filter into the rolling occupancy buffer; the buffer's occupancy flips go to OctoMap (the persistent 3-D
// map); the distance field around the vehicle is marked for recomputing (done when the planner next asks for a
// distance: a few times a second, not at every scan); the 2-D global grid's cells over voxel columns the scan
// changed are re-derived from their band. Planning reads the result through clearance().
//
// Which structure does what, and why:
//  - RollingVoxelMap: carving (hits and free rays) in bounded time per scan; forgets what leaves its window.
//  - DistanceField: exact signed EDT over a box around the vehicle, of the last scan, on demand (bounded time).
//  - PersistentMap (OctoMap): keeps everything the buffer learned, re-seeds it, saved as .bt.
//  - GlobalGrid2D: the front end's map over the whole flight area, kept and growing.

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agent/mapping/clearance.hpp"
#include "agent/mapping/distance_field.hpp"
#include "agent/mapping/grid2d.hpp"
#include "agent/mapping/persistent_map.hpp"
#include "agent/mapping/scan_filter.hpp"
#include "agent/mapping/voxel_map.hpp"
#include "common/config/mapping_params.hpp"

namespace swarm::mapping {

// What one scan cost and changed (CPU wall time of this thread per stage, milliseconds).
struct ScanUpdate {
  int returns = 0, hits = 0, free_rays = 0, dropped_peer = 0, flips = 0, columns = 0;
  int cells = 0;  // 2-D cells re-derived (under columns whose band changed)
  double filter_ms = 0, carve_ms = 0, octomap_ms = 0, grid_ms = 0;  // (the distance field is computed on demand)
  double localMs() const { return filter_ms + carve_ms; }           // the local map
  double totalMs() const { return filter_ms + carve_ms + octomap_ms + grid_ms; }
};

class Perception {
 public:
  // `params`: planner.mapping; `grid_cell`: the 2-D grid's cell (planner.grid_cell_m) [m];
  // `area_min`/`area_max`: the flight area (the scenario's bounds, the ground at area_min.z) [m];
  // `vehicle_radius`: own body (scan filter) and the 2-D inflation together with inflation_margin [m].
  Perception(const config::MappingParams& params, double grid_cell, const Eigen::Vector3d& area_min,
             const Eigen::Vector3d& area_max, double vehicle_radius);

  // `peers`: reported positions of live peers (masked out of the scan) [m].
  ScanUpdate integrate(const LidarScanData& scan, const std::vector<Eigen::Vector3d>& peers);

  const Clearance& clearance() const { return clearance_; }
  const GlobalGrid2D& grid() const { return grid_; }
  const RollingVoxelMap& local() const { return local_; }
  const DistanceField& field() const { return field_; }
  const PersistentMap& persistent() const { return persistent_; }
  int scans() const { return scans_; }

  // Bytes held by the maps (the octree counts its nodes).
  std::size_t memoryBytes() const;
  // Writes the octree (OctoMap .bt, for octovis) and the 2-D grid (PNG, with `marks`); throws when it cannot.
  void save(const std::string& octree_path, const std::string& grid_png_path,
            const std::vector<GlobalGrid2D::Mark>& marks = {});

 private:
  int project(const std::vector<RollingVoxelMap::TouchedColumn>& columns);  // returns the cells re-derived
  void markStale(const VoxelIndex& lo, const VoxelIndex& hi);

  config::MappingParams params_;
  double ground_z_;
  ScanFilter filter_;
  RollingVoxelMap local_;
  DistanceField field_;
  PersistentMap persistent_;
  GlobalGrid2D grid_;
  Clearance clearance_;
  FilteredScan filtered_;
  int band_z0_, band_z1_;                 // voxel z indices [z0, z1) of the projection band
  std::vector<std::uint32_t> projected_;  // per 2-D cell: the projection (count) that last re-derived it
  // Per 2-D cell: 1 when a voxel under it changed outside a scan (the window moved over it: cleared, re-seeded
  // from OctoMap) since it was last re-derived.
  std::vector<std::uint8_t> stale_;
  std::uint32_t projection_ = 0;
  int scans_ = 0;
};

}  // namespace swarm::mapping
