#pragma once
// The rolling occupancy buffer (Usenko et al. 2017): a dense ring buffer of log-odds voxels in a fixed-size
// window that follows the vehicle horizontally and spans the flight volume vertically. Every scan is carved
// into it (a return marks its voxel occupied, the ray to it free), in time bounded by the number of rays and
// the window's size, whatever the vehicle has flown before. It is the fast, forgetting layer: the distance
// field and the 2-D projection read it, OctoMap (persistent_map.hpp) keeps what it learns.
//
// Voxels are addressed by global integer coordinates, floor(p / voxel); a window slot holds the voxel whose
// coordinates are congruent to it modulo the window size, so moving the window only clears the slabs that
// leave it. Within one scan a voxel is updated at most once and a return beats a ray passing through it
// (OctoMap's rule), so grazing rays do not erode surfaces that the same scan sees.

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "common/config/mapping_params.hpp"

namespace swarm::mapping {

enum class Occupancy : std::uint8_t { kUnknown, kFree, kOccupied };

using VoxelIndex = Eigen::Vector3i;

class RollingVoxelMap {
 public:
  // One voxel's storage: its log-odds and the scan that last updated it, side by side, so that a ray's step
  // touches one cache line, not two.
  struct VoxelSlot {
    std::int8_t log_odds;
    std::uint8_t stamp;  // scan counter (mod 256) of the last update
  };
  // The window spans z in [z_min, z_max] (the flight volume, ground included) and local_size_xy around the
  // vehicle horizontally.
  RollingVoxelMap(const config::MappingParams& params, double z_min, double z_max);

  // Moves the window so that `p` is near its centre (when it is farther than local_recenter from it).
  // Returns true when it moved; `entered` then receives the global voxel boxes [min, max) that came in.
  bool follow(const Eigen::Vector3d& p, std::vector<std::pair<VoxelIndex, VoxelIndex>>* entered = nullptr);

  // Integrates one scan from `origin`: each return marks its voxel occupied and the ray to it free; each
  // entry of `free_ends` is the end of a ray that saw nothing up to there (carved free, no hit).
  // `hits_from` / `free_from` (empty, or one per ray): how far from the origin each ray's carving starts [m]
  // (ScanFilter thins the rays near the sensor, where they are denser than the voxels).
  void integrate(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& hits,
                 const std::vector<Eigen::Vector3f>& free_ends, const std::vector<float>& hits_from = {},
                 const std::vector<float>& free_from = {});

  Occupancy state(const VoxelIndex& v) const;  // kUnknown outside the window
  // The stored values of the voxel column (x, y) from windowMin().z() up, windowSize().z() of them, or nullptr
  // outside the window; read them with occupied()/unknown(). For loops that scan many voxels.
  const VoxelSlot* column(int x, int y) const;
  static bool occupied(const VoxelSlot& v) { return v.log_odds > 0; }
  static bool unknown(const VoxelSlot& v) { return v.log_odds == kUnknownValue; }
  double logOdds(const VoxelIndex& v) const;  // 0 for unknown
  // Sets a voxel from outside (OctoMap re-seeding a slab that re-enters the window); no change is recorded.
  void seed(const VoxelIndex& v, double log_odds);
  bool inWindow(const VoxelIndex& v) const;

  VoxelIndex indexOf(const Eigen::Vector3d& p) const;
  Eigen::Vector3d centerOf(const VoxelIndex& v) const;
  double voxel() const { return voxel_; }
  VoxelIndex windowMin() const { return origin_; }  // first global voxel of the window
  VoxelIndex windowSize() const { return size_; }   // voxels along x, y, z

  // Voxels whose occupancy (occupied or not) flipped since the last call, in global coordinates; may repeat.
  std::vector<VoxelIndex> takeFlips();
  // A voxel column (x, y in global coordinates) that the scans since the last call observed; `changed` when
  // one of its voxels went from unknown to known or flipped occupancy on the way (a voxel's state as the 2-D
  // projection reads it: unknown, free or occupied).
  struct TouchedColumn {
    Eigen::Vector2i xy;
    bool changed = false;
  };
  // Those columns, each once.
  std::vector<TouchedColumn> takeTouchedColumns();

  std::size_t memoryBytes() const;

 private:
  static constexpr std::int8_t kUnknownValue = -128;
  static constexpr double kQuantum = 0.05;  // log-odds per stored unit

  std::size_t slot(const VoxelIndex& v) const;  // v must be in the window
  std::size_t columnSlot(int x, int y) const;
  void update(const VoxelIndex& v, std::int8_t delta, bool hit);
  void updateSlot(std::size_t column, std::size_t slot, const VoxelIndex& v, std::int8_t delta, bool hit);
  struct RayWalk;
  // Sets `w` up for the ray origin-end clipped to the window; false when it misses the window.
  // The walk starts `from` metres from the origin.
  bool startRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& end, bool hit, double from, RayWalk& w) const;
  void castRays(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& ends, bool hit,
                const std::vector<float>& from);
  void clearSlab(const VoxelIndex& min, const VoxelIndex& max);

  double voxel_;
  double recenter_;
  VoxelIndex size_;
  VoxelIndex origin_ = VoxelIndex::Zero();
  Eigen::Vector2i phase_ = Eigen::Vector2i::Zero();  // ring position of origin_ (origin_ modulo the size)
  std::int8_t hit_, miss_, min_, max_;
  std::vector<VoxelSlot> voxels_;
  // Per column slot since the last takeTouchedColumns: 0 untouched, kTouched, or kTouched | kChanged.
  static constexpr std::uint8_t kTouched = 1, kChanged = 2;
  std::vector<std::uint8_t> column_seen_;
  std::uint8_t scan_ = 0;
  std::vector<VoxelIndex> flips_;
  std::vector<Eigen::Vector2i> touched_;
};

}  // namespace swarm::mapping
