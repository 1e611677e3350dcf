#include "agent/mapping/distance_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/core/timing_stats.hpp"

namespace swarm::mapping {

namespace {

constexpr float kInf = 1e18f;

// One 1-D squared distance transform (Felzenszwalb & Huttenlocher 2012): d[q] = min_p (q - p)^2 + f[p].
void edt1d(const float* f, int n, float* d, int* v, float* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    if (f[q] >= kInf) continue;
    while (true) {
      const int p = v[k];
      if (f[p] >= kInf) {  // the first parabola was a placeholder at infinity: replace it
        v[k] = q;
        z[k] = -kInf;
        z[k + 1] = kInf;
        break;
      }
      const float s = ((f[q] + static_cast<float>(q) * q) - (f[p] + static_cast<float>(p) * p)) /
                      (2.0f * static_cast<float>(q - p));
      if (s <= z[k]) {
        if (k == 0) {
          v[0] = q;
          z[0] = -kInf;
          z[1] = kInf;
          break;
        }
        --k;
        continue;
      }
      ++k;
      v[k] = q;
      z[k] = s;
      z[k + 1] = kInf;
      break;
    }
  }
  if (f[v[0]] >= kInf) {
    std::fill(d, d + n, kInf);
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < static_cast<float>(q)) ++k;
    const float dq = static_cast<float>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

DistanceField::DistanceField(const config::MappingParams& params, double floor_z)
    : voxel_(params.voxel), max_distance_(params.esdf_max_distance), floor_z_(floor_z) {
  half_xy_ = static_cast<int>(std::ceil((0.5 * params.esdf_size_xy + params.esdf_max_distance) / voxel_));
}

void DistanceField::transform(std::vector<float>& f) const {
  const int nx = dims_.x(), ny = dims_.y(), nz = dims_.z();
  const int n_max = std::max({nx, ny, nz});
  line_f_.resize(static_cast<std::size_t>(n_max));
  line_d_.resize(static_cast<std::size_t>(n_max));
  line_z_.resize(static_cast<std::size_t>(n_max) + 1);
  line_v_.resize(static_cast<std::size_t>(n_max));
  auto pass = [&](int n, std::size_t stride, auto&& starts) {
    starts([&](std::size_t base) {
      bool any = false;
      for (int i = 0; i < n; ++i) {
        line_f_[static_cast<std::size_t>(i)] = f[base + static_cast<std::size_t>(i) * stride];
        any = any || line_f_[static_cast<std::size_t>(i)] < kInf;
      }
      if (!any) return;
      edt1d(line_f_.data(), n, line_d_.data(), line_v_.data(), line_z_.data());
      for (int i = 0; i < n; ++i) f[base + static_cast<std::size_t>(i) * stride] = line_d_[static_cast<std::size_t>(i)];
    });
  };
  const std::size_t sz = 1, sy = static_cast<std::size_t>(nz), sx = static_cast<std::size_t>(ny) * nz;
  pass(nz, sz, [&](auto&& line) {
    for (int x = 0; x < nx; ++x)
      for (int y = 0; y < ny; ++y) line(x * sx + y * sy);
  });
  pass(ny, sy, [&](auto&& line) {
    for (int x = 0; x < nx; ++x)
      for (int z = 0; z < nz; ++z) line(x * sx + z * sz);
  });
  pass(nx, sx, [&](auto&& line) {
    for (int y = 0; y < ny; ++y)
      for (int z = 0; z < nz; ++z) line(y * sy + z * sz);
  });
}

void DistanceField::update(const RollingVoxelMap& map, const Eigen::Vector3d& centre) {
  pending_ = &map;
  centre_ = centre;
}

void DistanceField::compute() const {
  const double t0 = threadCpuMs();
  const RollingVoxelMap& map = *pending_;
  pending_ = nullptr;
  const VoxelIndex c = map.indexOf(centre_);
  const VoxelIndex wmin = map.windowMin(), wsize = map.windowSize();
  box_min_ = VoxelIndex(c.x() - half_xy_, c.y() - half_xy_, wmin.z());
  dims_ = VoxelIndex(2 * half_xy_, 2 * half_xy_, wsize.z());
  // Keep the box inside the window (it is smaller than the window by configuration).
  for (int a = 0; a < 2; ++a) {
    box_min_[a] = std::clamp(box_min_[a], wmin[a], wmin[a] + std::max(0, wsize[a] - dims_[a]));
    dims_[a] = std::min(dims_[a], wsize[a]);
  }
  const std::size_t n = static_cast<std::size_t>(dims_.x()) * dims_.y() * dims_.z();
  outside_.resize(n);
  bool any_occupied = false;
  for (int x = 0; x < dims_.x(); ++x) {
    for (int y = 0; y < dims_.y(); ++y) {
      float* out = &outside_[(static_cast<std::size_t>(x) * dims_.y() + y) * dims_.z()];
      const RollingVoxelMap::VoxelSlot* col = map.column(box_min_.x() + x, box_min_.y() + y);
      for (int z = 0; z < dims_.z(); ++z) {
        const bool occ = col != nullptr && RollingVoxelMap::occupied(col[z]);
        out[z] = occ ? 0.0f : kInf;
        any_occupied = any_occupied || occ;
      }
    }
  }
  values_.resize(n);
  const float vmax = static_cast<float>(max_distance_);
  if (!any_occupied) {
    std::fill(values_.begin(), values_.end(), vmax);
  } else {
    transform(outside_);
    const float h = static_cast<float>(voxel_);
    for (std::size_t j = 0; j < n; ++j) {
      values_[j] = outside_[j] > 0.0f ? std::min(std::sqrt(outside_[j]) * h, vmax) : -h;
    }
  }
  ++computed_;
  compute_ms_ += threadCpuMs() - t0;
}

double DistanceField::distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const {
  const double to_floor = p.z() - floor_z_;
  const double d = obstacleDistance(p, gradient);
  if (to_floor < d) {
    if (gradient != nullptr) *gradient = Eigen::Vector3d::UnitZ();
    return std::max(to_floor, -max_distance_);
  }
  return d;
}

double DistanceField::obstacleDistance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const {
  refresh();
  if (gradient != nullptr) gradient->setZero();
  if (values_.empty()) return max_distance_;
  // Continuous coordinates of p with voxel centres at integers.
  const Eigen::Vector3d u = p / voxel_ - box_min_.cast<double>() - Eigen::Vector3d::Constant(0.5);
  Eigen::Vector3i i0 = u.array().floor().cast<int>();
  if ((u.array() < -0.5).any() || (u.array() > (dims_.cast<double>().array() - 0.5)).any()) return max_distance_;
  // Clamp the cell so that all eight corners exist (at the box faces the field is extrapolated flat).
  Eigen::Vector3d w = u - i0.cast<double>();
  for (int a = 0; a < 3; ++a) {
    if (dims_[a] < 2) {
      i0[a] = 0;
      w[a] = 0;
    } else if (i0[a] < 0) {
      i0[a] = 0;
      w[a] = 0;
    } else if (i0[a] > dims_[a] - 2) {
      i0[a] = dims_[a] - 2;
      w[a] = 1;
    }
  }
  const int x1 = std::min(i0.x() + 1, dims_.x() - 1), y1 = std::min(i0.y() + 1, dims_.y() - 1),
            z1 = std::min(i0.z() + 1, dims_.z() - 1);
  const double c000 = at(i0.x(), i0.y(), i0.z()), c100 = at(x1, i0.y(), i0.z());
  const double c010 = at(i0.x(), y1, i0.z()), c110 = at(x1, y1, i0.z());
  const double c001 = at(i0.x(), i0.y(), z1), c101 = at(x1, i0.y(), z1);
  const double c011 = at(i0.x(), y1, z1), c111 = at(x1, y1, z1);
  const double c00 = c000 + (c100 - c000) * w.x(), c10 = c010 + (c110 - c010) * w.x();
  const double c01 = c001 + (c101 - c001) * w.x(), c11 = c011 + (c111 - c011) * w.x();
  const double c0 = c00 + (c10 - c00) * w.y(), c1 = c01 + (c11 - c01) * w.y();
  const double value = c0 + (c1 - c0) * w.z();
  if (gradient != nullptr) {
    const double gz = (c1 - c0);
    const double gy = (1 - w.z()) * (c10 - c00) + w.z() * (c11 - c01);
    const double gx = (1 - w.z()) * ((1 - w.y()) * (c100 - c000) + w.y() * (c110 - c010)) +
                      w.z() * ((1 - w.y()) * (c101 - c001) + w.y() * (c111 - c011));
    *gradient = Eigen::Vector3d(gx, gy, gz) / voxel_;
  }
  return value;
}

std::size_t DistanceField::memoryBytes() const {
  return (values_.capacity() + outside_.capacity() + line_f_.capacity() + line_d_.capacity() +
          line_z_.capacity()) * sizeof(float) + line_v_.capacity() * sizeof(int) + sizeof(*this);
}

}  // namespace swarm::mapping
