#include "agent/mapping/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace swarm::mapping {

namespace {

int positiveMod(int a, int b) {
  const int m = a % b;
  return m < 0 ? m + b : m;
}
std::int8_t quantize(double log_odds, double quantum) {
  return static_cast<std::int8_t>(std::clamp(std::lround(log_odds / quantum), -127L, 127L));
}

}  // namespace

RollingVoxelMap::RollingVoxelMap(const config::MappingParams& params, double z_min, double z_max)
    : voxel_(params.voxel), recenter_(params.local_recenter) {
  const int nxy = static_cast<int>(std::ceil(params.local_size_xy / voxel_));
  const int z0 = static_cast<int>(std::floor(z_min / voxel_));
  const int z1 = static_cast<int>(std::ceil(z_max / voxel_));
  size_ = VoxelIndex(nxy, nxy, std::max(1, z1 - z0));
  origin_ = VoxelIndex(-nxy / 2, -nxy / 2, z0);
  phase_ = Eigen::Vector2i(positiveMod(origin_.x(), nxy), positiveMod(origin_.y(), nxy));
  hit_ = quantize(params.hit_log_odds, kQuantum);
  miss_ = quantize(params.miss_log_odds, kQuantum);
  min_ = quantize(params.min_log_odds, kQuantum);
  max_ = quantize(params.max_log_odds, kQuantum);
  if (hit_ == 0) hit_ = 1;
  if (miss_ == 0) miss_ = -1;
  const std::size_t n = static_cast<std::size_t>(size_.x()) * size_.y() * size_.z();
  voxels_.assign(n, VoxelSlot{kUnknownValue, 0});
  column_seen_.assign(static_cast<std::size_t>(size_.x()) * size_.y(), 0);
}

bool RollingVoxelMap::inWindow(const VoxelIndex& v) const {
  return (v.array() >= origin_.array()).all() && (v.array() < (origin_ + size_).array()).all();
}

// Ring position without a division per voxel: v - origin is in [0, size), shifted by the origin's phase.
std::size_t RollingVoxelMap::columnSlot(int x, int y) const {
  int rx = x - origin_.x() + phase_.x();
  int ry = y - origin_.y() + phase_.y();
  if (rx >= size_.x()) rx -= size_.x();
  if (ry >= size_.y()) ry -= size_.y();
  return static_cast<std::size_t>(rx) * size_.y() + static_cast<std::size_t>(ry);
}

std::size_t RollingVoxelMap::slot(const VoxelIndex& v) const {
  return columnSlot(v.x(), v.y()) * size_.z() + static_cast<std::size_t>(v.z() - origin_.z());
}

const RollingVoxelMap::VoxelSlot* RollingVoxelMap::column(int x, int y) const {
  if (x < origin_.x() || y < origin_.y() || x >= origin_.x() + size_.x() || y >= origin_.y() + size_.y()) {
    return nullptr;
  }
  return &voxels_[columnSlot(x, y) * size_.z()];
}

VoxelIndex RollingVoxelMap::indexOf(const Eigen::Vector3d& p) const { return (p / voxel_).array().floor().cast<int>(); }

Eigen::Vector3d RollingVoxelMap::centerOf(const VoxelIndex& v) const {
  return (v.cast<double>().array() + 0.5) * voxel_;
}

Occupancy RollingVoxelMap::state(const VoxelIndex& v) const {
  if (!inWindow(v)) return Occupancy::kUnknown;
  const std::int8_t lo = voxels_[slot(v)].log_odds;
  if (lo == kUnknownValue) return Occupancy::kUnknown;
  return lo > 0 ? Occupancy::kOccupied : Occupancy::kFree;
}

double RollingVoxelMap::logOdds(const VoxelIndex& v) const {
  if (!inWindow(v)) return 0.0;
  const std::int8_t lo = voxels_[slot(v)].log_odds;
  return lo == kUnknownValue ? 0.0 : lo * kQuantum;
}

void RollingVoxelMap::seed(const VoxelIndex& v, double log_odds) {
  if (!inWindow(v)) return;
  voxels_[slot(v)].log_odds = std::clamp(quantize(log_odds, kQuantum), min_, max_);
}

bool RollingVoxelMap::follow(const Eigen::Vector3d& p, std::vector<std::pair<VoxelIndex, VoxelIndex>>* entered) {
  const Eigen::Vector2d centre = (origin_.head<2>().cast<double>() + 0.5 * size_.head<2>().cast<double>()) * voxel_;
  if ((p.head<2>() - centre).cwiseAbs().maxCoeff() <= recenter_) return false;
  const VoxelIndex at = indexOf(p);
  VoxelIndex next = origin_;
  next.x() = at.x() - size_.x() / 2;
  next.y() = at.y() - size_.y() / 2;
  // Slots are shared modulo the size: what enters takes the slots of what leaves. Clear the entering
  // boxes (two slabs, x first, then y on the already moved x range).
  const VoxelIndex old = origin_;
  origin_ = next;
  phase_ = Eigen::Vector2i(positiveMod(next.x(), size_.x()), positiveMod(next.y(), size_.y()));
  auto clearAxis = [&](int axis, const VoxelIndex& box_min, const VoxelIndex& box_max) {
    VoxelIndex lo = box_min, hi = box_max;
    const int shift = next[axis] - old[axis];
    if (shift == 0) return;
    if (std::abs(shift) >= size_[axis]) {
      lo[axis] = next[axis];
      hi[axis] = next[axis] + size_[axis];
    } else if (shift > 0) {
      lo[axis] = old[axis] + size_[axis];
      hi[axis] = next[axis] + size_[axis];
    } else {
      lo[axis] = next[axis];
      hi[axis] = old[axis];
    }
    clearSlab(lo, hi);
    if (entered != nullptr) entered->emplace_back(lo, hi);
  };
  VoxelIndex box_min = next, box_max = next + size_;
  // x slab over the full new y range; y slab over the new x range minus the x slab (cleared twice is harmless)
  clearAxis(0, box_min, box_max);
  clearAxis(1, box_min, box_max);
  return true;
}

void RollingVoxelMap::clearSlab(const VoxelIndex& min, const VoxelIndex& max) {
  for (int x = min.x(); x < max.x(); ++x) {
    for (int y = min.y(); y < max.y(); ++y) {
      const std::size_t c = columnSlot(x, y);
      auto first = voxels_.begin() + static_cast<std::ptrdiff_t>(c * size_.z());
      std::for_each(first, first + size_.z(), [](VoxelSlot& v) { v.log_odds = kUnknownValue; });
      column_seen_[c] = 0;
    }
  }
}

void RollingVoxelMap::update(const VoxelIndex& v, std::int8_t delta, bool hit) {
  const std::size_t column = columnSlot(v.x(), v.y());
  updateSlot(column, column * size_.z() + static_cast<std::size_t>(v.z() - origin_.z()), v, delta, hit);
}

void RollingVoxelMap::updateSlot(std::size_t column, std::size_t s, const VoxelIndex& v, std::int8_t delta, bool hit) {
  VoxelSlot& voxel = voxels_[s];
  if (voxel.stamp == scan_) return;  // once per scan; the returns went first
  voxel.stamp = scan_;
  std::int8_t& lo = voxel.log_odds;
  const bool was_unknown = lo == kUnknownValue;
  const bool was_occupied = !was_unknown && lo > 0;
  const int base = was_unknown ? 0 : lo;
  lo = static_cast<std::int8_t>(std::clamp<int>(base + delta, min_, max_));
  if (hit && lo <= 0) lo = 1;  // a return always leaves its voxel occupied
  const bool flipped = (lo > 0) != was_occupied;
  if (flipped) flips_.push_back(v);
  const std::uint8_t mark = (flipped || was_unknown) ? kTouched | kChanged : kTouched;
  std::uint8_t& seen = column_seen_[column];
  if ((seen & mark) != mark) {
    if (seen == 0) touched_.emplace_back(v.x(), v.y());
    seen |= mark;
  }
}

// One ray's 3-D digital differential analyser (Amanatides & Woo) over the voxels from origin to end, clipped to
// the window: the end voxel gets the hit, every voxel before it a miss. The clipped segment's voxel count is
// known up front, and the ring slot is advanced with the voxel, so a step costs no bounds check and no division.
struct RollingVoxelMap::RayWalk {
  double t_max[3], t_delta[3];
  int ring[3];   // ring coordinates of the voxel (z: from the window's floor)
  int voxel[3];  // global coordinates of the voxel
  int step[3];
  int left;       // steps to the last voxel
  bool miss_end;  // the last voxel gets a miss too (a free ray, or a return outside the window)
};

bool RollingVoxelMap::startRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& end, bool hit, double from,
                               RayWalk& w) const {
  const Eigen::Vector3d lo = origin_.cast<double>() * voxel_;
  const Eigen::Vector3d hi = (origin_ + size_).cast<double>() * voxel_;
  const Eigen::Vector3d d = end - origin;
  // Clip the segment [from / |d|, 1] to the window (slab method).
  double t0 = 0.0, t1 = 1.0;
  if (from > 0.0) {
    const double length = d.norm();
    if (from >= length) return false;
    t0 = from / length;
  }
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (origin[a] < lo[a] || origin[a] >= hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - origin[a]) / d[a], tb = (hi[a] - origin[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return false;
  w.miss_end = !(hit && t1 >= 1.0);  // a return inside the window was applied before the rays
  const Eigen::Vector3d a = origin + d * t0;
  const Eigen::Vector3d b = origin + d * std::min(t1, 1.0);
  const VoxelIndex top = origin_ + size_ - VoxelIndex::Ones();
  const VoxelIndex v = indexOf(a).cwiseMax(origin_).cwiseMin(top);
  const VoxelIndex last = indexOf(b).cwiseMax(origin_).cwiseMin(top);
  const Eigen::Vector3d dir = d.normalized();
  for (int k = 0; k < 3; ++k) {
    if (dir[k] > 0) {
      w.step[k] = 1;
      w.t_delta[k] = voxel_ / dir[k];
      w.t_max[k] = ((v[k] + 1) * voxel_ - a[k]) / dir[k];
    } else if (dir[k] < 0) {
      w.step[k] = -1;
      w.t_delta[k] = -voxel_ / dir[k];
      w.t_max[k] = (v[k] * voxel_ - a[k]) / dir[k];
    } else {
      w.step[k] = 0;
      w.t_delta[k] = w.t_max[k] = std::numeric_limits<double>::infinity();
    }
    w.voxel[k] = v[k];
  }
  w.ring[0] = v.x() - origin_.x() + phase_.x();
  w.ring[1] = v.y() - origin_.y() + phase_.y();
  w.ring[2] = v.z() - origin_.z();
  if (w.ring[0] >= size_.x()) w.ring[0] -= size_.x();
  if (w.ring[1] >= size_.y()) w.ring[1] -= size_.y();
  w.left = (last - v).cwiseAbs().sum();
  return true;
}

// Walks several rays at once, one step of each in turn: a single walk is a chain of dependent steps (which
// axis next depends on the last step), and independent walks side by side let the processor overlap them.
// The updates are the same whatever the order (a miss per voxel per scan, returns first), so the map is too;
// only the order of the flip and touched-column lists differs from walking the rays one by one.
void RollingVoxelMap::castRays(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& ends, bool hit,
                               const std::vector<float>& from) {
  constexpr int kLanes = 4;
  RayWalk lanes[kLanes];
  int active = 0;
  std::size_t next = 0;
  auto refill = [&](int lane) {
    while (next < ends.size()) {
      const double start = from.empty() ? 0.0 : from[next];
      if (startRay(origin, ends[next++].cast<double>(), hit, start, lanes[lane])) return true;
    }
    return false;
  };
  for (; active < kLanes && refill(active); ++active) {
  }
  const int nx = size_.x(), ny = size_.y(), nz = size_.z();
  const int wrap[3] = {nx, ny, std::numeric_limits<int>::max() / 2};  // z never wraps
  // One turn of lane w: a step (the voxel it leaves gets its miss), or at the end the last voxel's miss;
  // false when the ray is finished.
  auto turn = [&](RayWalk& w) {
    const std::size_t column = static_cast<std::size_t>(w.ring[0]) * ny + w.ring[1];
    const std::size_t at = column * nz + w.ring[2];
    if (w.left == 0) {
      const VoxelIndex v(w.voxel[0], w.voxel[1], w.voxel[2]);
      if (w.miss_end && inWindow(v) && voxels_[at].stamp != scan_) updateSlot(column, at, v, miss_, false);
      return false;
    }
    // Most steps near the sensor meet a voxel another ray of this scan carved already: test that here.
    if (voxels_[at].stamp != scan_) {
      updateSlot(column, at, VoxelIndex(w.voxel[0], w.voxel[1], w.voxel[2]), miss_, false);
    }
    // The axis of the smallest t_max (ties to the lower axis), without a branch.
    const int c01 = w.t_max[1] < w.t_max[0], c02 = w.t_max[2] < w.t_max[0], c12 = w.t_max[2] < w.t_max[1];
    const int z = (c01 & c12) | ((1 - c01) & c02);
    const int k = 2 * z + (1 - z) * c01;
    w.voxel[k] += w.step[k];
    w.t_max[k] += w.t_delta[k];
    --w.left;
    int rk = w.ring[k] + w.step[k];
    rk += (rk < 0) * wrap[k] - (rk >= wrap[k]) * wrap[k];
    w.ring[k] = rk;
    // A step out of the window's height is numerical drift at its floor or ceiling: the walk ends there.
    return static_cast<unsigned>(w.ring[2]) < static_cast<unsigned>(nz);
  };
  while (active > 0) {
    for (int j = 0; j < active; ++j) {
      if (turn(lanes[j])) continue;
      // This lane's ray is done: take the next one, or close the gap.
      if (!refill(j)) {
        lanes[j] = lanes[--active];
        --j;
      }
    }
  }
}

void RollingVoxelMap::integrate(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3f>& hits,
                                const std::vector<Eigen::Vector3f>& free_ends, const std::vector<float>& hits_from,
                                const std::vector<float>& free_from) {
  if ((!hits_from.empty() && hits_from.size() != hits.size()) ||
      (!free_from.empty() && free_from.size() != free_ends.size())) {
    throw std::invalid_argument("RollingVoxelMap::integrate: a start distance per ray, or none");
  }
  if (++scan_ == 0) {  // the stamp wrapped: forget old stamps so that none collides with this scan's
    for (VoxelSlot& v : voxels_) v.stamp = 0;
    scan_ = 1;
  }
  for (const Eigen::Vector3f& p : hits) {
    const VoxelIndex v = indexOf(p.cast<double>());
    if (inWindow(v)) update(v, hit_, true);
  }
  castRays(origin, hits, true, hits_from);
  castRays(origin, free_ends, false, free_from);
}

std::vector<VoxelIndex> RollingVoxelMap::takeFlips() {
  std::vector<VoxelIndex> out;
  out.swap(flips_);
  return out;
}

std::vector<RollingVoxelMap::TouchedColumn> RollingVoxelMap::takeTouchedColumns() {
  std::vector<TouchedColumn> out;
  out.reserve(touched_.size());
  for (const Eigen::Vector2i& xy : touched_) {
    out.push_back({xy, (column_seen_[columnSlot(xy.x(), xy.y())] & kChanged) != 0});
  }
  touched_.clear();
  std::fill(column_seen_.begin(), column_seen_.end(), 0);
  return out;
}

std::size_t RollingVoxelMap::memoryBytes() const {
  return voxels_.capacity() * sizeof(VoxelSlot) + column_seen_.capacity() +
         (flips_.capacity() + touched_.capacity()) * sizeof(VoxelIndex) + sizeof(*this);
}

}  // namespace swarm::mapping
