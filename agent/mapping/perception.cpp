#include "agent/mapping/perception.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace swarm::mapping {

namespace {

double msSince(std::chrono::steady_clock::time_point& t) {
  const auto now = std::chrono::steady_clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - t).count();
  t = now;
  return ms;
}

}  // namespace

Perception::Perception(const config::MappingParams& params, double grid_cell, const Eigen::Vector3d& area_min,
                       const Eigen::Vector3d& area_max, double vehicle_radius)
    : params_(params),
      ground_z_(area_min.z()),
      filter_(params, vehicle_radius + 0.05, area_min.z()),
      local_(params, area_min.z() - 2 * params.voxel, area_max.z() + params.voxel),
      field_(params, area_min.z()),
      persistent_(params.voxel),
      grid_(area_min.head<2>(), area_max.head<2>(), grid_cell, vehicle_radius + params.inflation_margin),
      clearance_(grid_, field_, &local_, vehicle_radius) {
  band_z0_ = static_cast<int>(std::ceil((ground_z_ + params.band_min_above_ground) / params.voxel - 0.5));
  band_z1_ = static_cast<int>(std::ceil((ground_z_ + params.band_max) / params.voxel - 0.5));
}

ScanUpdate Perception::integrate(const LidarScanData& scan, const std::vector<Eigen::Vector3d>& peers) {
  ScanUpdate u;
  auto t = std::chrono::steady_clock::now();
  filter_.apply(scan, peers, filtered_);
  u.returns = filtered_.returns_in;
  u.hits = static_cast<int>(filtered_.hits.size());
  u.free_rays = static_cast<int>(filtered_.free_ends.size());
  u.dropped_peer = filtered_.dropped_peer;
  u.filter_ms = msSince(t);

  std::vector<std::pair<VoxelIndex, VoxelIndex>> entered;
  if (local_.follow(scan.sensor_position, &entered)) {
    for (const auto& [lo, hi] : entered) {
      persistent_.seed(local_, lo, hi);
      markStale(lo, hi);
    }
  }
  local_.integrate(filtered_.origin, filtered_.hits, filtered_.free_ends, filtered_.hits_from, filtered_.free_from);
  u.carve_ms = msSince(t);

  const std::vector<VoxelIndex> flips = local_.takeFlips();
  u.flips = static_cast<int>(flips.size());
  persistent_.apply(local_, flips);
  u.octomap_ms = msSince(t);

  field_.update(local_, scan.sensor_position);  // computed when the planner first asks

  const std::vector<RollingVoxelMap::TouchedColumn> columns = local_.takeTouchedColumns();
  u.columns = static_cast<int>(columns.size());
  u.cells = project(columns);
  u.grid_ms = msSince(t);
  ++scans_;
  return u;
}

// The 2-D cells over the voxel columns [lo, hi) (x, y) must be re-derived when a scan next touches them.
void Perception::markStale(const VoxelIndex& lo, const VoxelIndex& hi) {
  const std::size_t width = static_cast<std::size_t>(grid_.width());
  stale_.resize(width * static_cast<std::size_t>(grid_.height()), 0);
  const double v = params_.voxel;
  for (int x = lo.x(); x < hi.x(); ++x) {
    for (int y = lo.y(); y < hi.y(); ++y) {
      const Eigen::Vector2i cell = grid_.cellOf((Eigen::Vector2d(x, y).array() + 0.5).matrix() * v);
      if (grid_.inside(cell))
        stale_[static_cast<std::size_t>(cell.y()) * width + static_cast<std::size_t>(cell.x())] = 1;
    }
  }
}

// Re-derives the 2-D cells under the touched voxel columns from the band of the rolling buffer: occupied when
// any voxel in the band is; free when the band was seen and nothing in it is occupied. A cell that was
// occupied is cleared only when at least half of its band has been seen free (a slab that has just re-entered
// the window and is only partly observed does not erase a remembered obstacle). Only the cells whose band
// can read differently from when they were last derived: a voxel under them changed state in this scan
// (unknown to known, or occupancy), or outside a scan (stale_). Re-deriving any other cell would give what
// it already holds.
int Perception::project(const std::vector<RollingVoxelMap::TouchedColumn>& columns) {
  int cells = 0;
  const double v = params_.voxel, c = grid_.cellSize();
  // Each cell once (many columns share a cell): a per-cell stamp of the last projection that did it.
  const std::size_t width = static_cast<std::size_t>(grid_.width());
  projected_.resize(width * static_cast<std::size_t>(grid_.height()), 0);
  stale_.resize(projected_.size(), 0);
  ++projection_;
  for (const RollingVoxelMap::TouchedColumn& column : columns) {
    const Eigen::Vector2i cell = grid_.cellOf((column.xy.cast<double>().array() + 0.5).matrix() * v);
    if (!grid_.inside(cell)) continue;
    const std::size_t index = static_cast<std::size_t>(cell.y()) * width + static_cast<std::size_t>(cell.x());
    if (!column.changed && stale_[index] == 0) continue;
    std::uint32_t& stamp = projected_[index];
    if (stamp == projection_) continue;
    stamp = projection_;
    stale_[index] = 0;
    ++cells;
    const Eigen::Vector2d lo = grid_.centerOf(cell) - Eigen::Vector2d::Constant(0.5 * c);
    // Voxel columns whose centres lie in the cell.
    const int x0 = static_cast<int>(std::ceil(lo.x() / v - 0.5)),
              x1 = static_cast<int>(std::ceil((lo.x() + c) / v - 0.5));
    const int y0 = static_cast<int>(std::ceil(lo.y() / v - 0.5)),
              y1 = static_cast<int>(std::ceil((lo.y() + c) / v - 0.5));
    int occupied = 0, free = 0, total = 0;
    const int z0 = std::max(band_z0_ - local_.windowMin().z(), 0);
    const int z1 = std::min(band_z1_ - local_.windowMin().z(), local_.windowSize().z());
    for (int x = x0; x < x1 && occupied == 0; ++x) {
      for (int y = y0; y < y1 && occupied == 0; ++y) {
        const RollingVoxelMap::VoxelSlot* col = local_.column(x, y);
        if (col == nullptr) continue;
        for (int z = z0; z < z1; ++z) {
          ++total;
          if (RollingVoxelMap::occupied(col[z])) {
            ++occupied;
            break;
          }
          free += !RollingVoxelMap::unknown(col[z]);
        }
      }
    }
    const Cell before = grid_.cell(cell);
    if (occupied > 0) {
      grid_.set(cell, Cell::kOccupied);
    } else if (free > 0 && (before != Cell::kOccupied || 2 * free >= total)) {
      grid_.set(cell, Cell::kFree);
    }
  }
  return cells;
}

std::size_t Perception::memoryBytes() const {
  return local_.memoryBytes() + field_.memoryBytes() + persistent_.memoryBytes() + grid_.memoryBytes() +
         (filtered_.hits.capacity() + filtered_.free_ends.capacity()) * sizeof(Eigen::Vector3f) +
         projected_.capacity() * sizeof(std::uint32_t) + stale_.capacity();
}

void Perception::save(const std::string& octree_path, const std::string& grid_png_path,
                      const std::vector<GlobalGrid2D::Mark>& marks) {
  persistent_.save(octree_path);
  grid_.writePng(grid_png_path, marks);
}

}  // namespace swarm::mapping
