#include "agent/mapping/persistent_map.hpp"

#include <cmath>
#include <stdexcept>

namespace swarm::mapping {

namespace {
octomap::point3d toOcto(const Eigen::Vector3d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}
}  // namespace

PersistentMap::PersistentMap(double voxel) : tree_(voxel), voxel_(voxel) {}

void PersistentMap::apply(const RollingVoxelMap& map, const std::vector<VoxelIndex>& flips) {
  for (const VoxelIndex& v : flips) {
    if (!map.inWindow(v)) continue;
    octomap::OcTreeKey key;
    if (!tree_.coordToKeyChecked(toOcto(map.centerOf(v)), key)) continue;
    const Occupancy s = map.state(v);
    if (s == Occupancy::kUnknown) continue;
    tree_.setNodeValue(key, static_cast<float>(map.logOdds(v)), /*lazy_eval=*/true);
  }
  if (!flips.empty()) tree_.updateInnerOccupancy();
}

void PersistentMap::seed(RollingVoxelMap& map, const VoxelIndex& min, const VoxelIndex& max) const {
  if ((max.array() <= min.array()).any()) return;
  const octomap::point3d lo = toOcto(min.cast<double>() * voxel_ + Eigen::Vector3d::Constant(0.25 * voxel_));
  const octomap::point3d hi = toOcto(max.cast<double>() * voxel_ - Eigen::Vector3d::Constant(0.25 * voxel_));
  for (auto it = tree_.begin_leafs_bbx(lo, hi), end = tree_.end_leafs_bbx(); it != end; ++it) {
    // A leaf may be a pruned inner node covering several voxels.
    const double size = it.getSize();
    const octomap::point3d c = it.getCoordinate();
    const Eigen::Vector3d corner = Eigen::Vector3d(c.x(), c.y(), c.z()) - Eigen::Vector3d::Constant(0.5 * size);
    const int n = std::max(1, static_cast<int>(std::lround(size / voxel_)));
    const VoxelIndex first = map.indexOf(corner + Eigen::Vector3d::Constant(0.5 * voxel_));
    for (int x = 0; x < n; ++x)
      for (int y = 0; y < n; ++y)
        for (int z = 0; z < n; ++z) {
          const VoxelIndex v = first + VoxelIndex(x, y, z);
          if ((v.array() >= min.array()).all() && (v.array() < max.array()).all()) map.seed(v, it->getLogOdds());
        }
  }
}

bool PersistentMap::occupied(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* n = tree_.search(toOcto(p));
  return n != nullptr && tree_.isNodeOccupied(n);
}

std::size_t PersistentMap::occupiedLeaves() const {
  std::size_t n = 0;
  for (auto it = tree_.begin_leafs(), end = tree_.end_leafs(); it != end; ++it) n += tree_.isNodeOccupied(*it);
  return n;
}

void PersistentMap::save(const std::string& path) {
  tree_.toMaxLikelihood();
  tree_.prune();
  if (!tree_.writeBinary(path)) throw std::runtime_error(path + ": OctoMap could not write the map");
}

}  // namespace swarm::mapping
