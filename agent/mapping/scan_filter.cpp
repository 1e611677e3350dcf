#include "agent/mapping/scan_filter.hpp"

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>

namespace swarm::mapping {
namespace {

// Near-ray thinning. Close to the sensor the rays of a revolution are much closer together than a voxel, so
// most of them carve voxels that their neighbours carve too. Three tiers by the ray's channel c and azimuth
// index a: every fourth azimuth of every second channel, and all of the lowest and the highest channel (the
// edges of the field of view have no neighbour beyond them), is carved from the sensor; the other even
// azimuths from `near`, where the first tier's rays are a voxel apart; the odd azimuths from 2 x near, where
// the first two tiers' are. Beyond each start the carving rays are at most a voxel apart, as all of them are
// beyond 2 x near. What a ray does not carve stays as it was until another ray or scan crosses it: never
// freer than all rays would make it.
float thinnedStart(int channel, int channels, int azimuth, float near) {
  const int a = ((azimuth % 4) + 4) % 4;
  if (channel <= 0 || channel >= channels - 1 || (a == 0 && channel % 2 == 0)) return 0.0f;
  return a % 2 == 0 ? near : 2.0f * near;
}

}  // namespace

ScanFilter::ScanFilter(const config::MappingParams& params, double body_radius, double floor_z)
    : params_(params), body_radius_(body_radius), floor_z_(floor_z) {}

void ScanFilter::apply(const LidarScanData& scan, const std::vector<Eigen::Vector3d>& peers, FilteredScan& out) const {
  out.origin = scan.sensor_position;
  out.hits.clear();
  out.free_ends.clear();
  out.hits_from.clear();
  out.free_from.clear();
  const double elevation_step =
      scan.channels > 1 ? (scan.elevation_max - scan.elevation_min) / (scan.channels - 1) : 0.0;
  const double spread = std::max(4.0 * scan.azimuth_step, 2.0 * elevation_step);
  const bool thin = params_.near_ray_thinning && spread > 0.0;
  const float near = thin ? static_cast<float>(params_.voxel / spread) : 0.0f;
  // The start of the ray i of the scan, with thinning.
  const auto from = [&](int i) {
    if (!thin) return;
    out.free_from.push_back(thinnedStart(i / scan.azimuth_count, scan.channels, i % scan.azimuth_count, near));
  };
  out.returns_in = 0;
  out.dropped_body = out.dropped_range = out.dropped_peer = out.dropped_floor = 0;
  const Eigen::Vector3f origin = scan.sensor_position.cast<float>();
  const float range_free = static_cast<float>(std::min(params_.max_range, scan.range_max));
  const double peer_r2 = params_.peer_mask_radius * params_.peer_mask_radius;

  pcl::PointCloud<pcl::PointXYZ>::Ptr kept(new pcl::PointCloud<pcl::PointXYZ>);
  kept->reserve(scan.points.size());
  std::size_t next_point = 0;
  const int rays = scan.channels * scan.azimuth_count;
  for (int i = 0; i < rays && i < static_cast<int>(scan.ranges.size()); ++i) {
    const float r = scan.ranges[static_cast<std::size_t>(i)];
    if (r <= 0.0f || next_point >= scan.points.size()) {
      const Eigen::Vector3d dir =
          scan.sensor_orientation * scan.direction(i / scan.azimuth_count, i % scan.azimuth_count);
      out.free_ends.push_back(origin + range_free * dir.cast<float>());
      from(i);
      continue;
    }
    const Eigen::Vector3f& p = scan.points[next_point++];
    ++out.returns_in;
    if (r < body_radius_) {
      ++out.dropped_body;
      continue;
    }
    if (r > range_free) {
      ++out.dropped_range;
      out.free_ends.push_back(origin + (p - origin) * (range_free / r));
      from(i);
      continue;
    }
    if (p.z() < floor_z_ + 0.5 * params_.voxel) {
      ++out.dropped_floor;
      out.free_ends.push_back(p);
      from(i);
      continue;
    }
    bool on_peer = false;
    for (const Eigen::Vector3d& q : peers) {
      if ((p.cast<double>() - q).squaredNorm() < peer_r2) {
        on_peer = true;
        break;
      }
    }
    if (on_peer) {
      // Not an obstacle, but the space in front of the peer was seen free.
      ++out.dropped_peer;
      const float shorten = std::max(0.0f, r - static_cast<float>(params_.peer_mask_radius));
      out.free_ends.push_back(origin + (p - origin) * (shorten / r));
      from(i);
      continue;
    }
    kept->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }

  pcl::PointCloud<pcl::PointXYZ> down;
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  const float leaf = static_cast<float>(params_.voxel);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.setInputCloud(kept);
  grid.filter(down);
  out.hits.reserve(down.size());
  for (const pcl::PointXYZ& q : down) out.hits.emplace_back(q.x, q.y, q.z);
  if (!thin) return;
  // Returns, one per voxel, are already no denser than the voxels where they are, and closer to the sensor
  // their rays converge (at a fraction f of a return's range, neighbours are f voxels apart). Every other
  // voxel of a surface, as a checkerboard, is carved from the sensor; the others from 1/sqrt(2) of their
  // range on, where the first half's rays are at most a voxel apart. The returns of the lowest and the highest
  // channel are all carved from the sensor, as their free rays are (the edges of the field of view).
  out.hits_from.reserve(out.hits.size());
  const Eigen::Quaternionf to_sensor = scan.sensor_orientation.cast<float>().conjugate();
  const float edge_low = static_cast<float>(std::sin(scan.elevation_min + 0.5 * elevation_step));
  const float edge_high = static_cast<float>(std::sin(scan.elevation_max - 0.5 * elevation_step));
  for (const Eigen::Vector3f& h : out.hits) {
    const Eigen::Vector3i v = (h / leaf).array().floor().cast<int>();
    const Eigen::Vector3f d = to_sensor * (h - origin);
    const float sin_elevation = d.z() / std::max(d.norm(), 1e-6f);
    const bool first = ((v.x() + v.y() + v.z()) & 1) == 0 || sin_elevation <= edge_low || sin_elevation >= edge_high;
    out.hits_from.push_back(first ? 0.0f : static_cast<float>(M_SQRT1_2) * (h - origin).norm());
  }
}

}  // namespace swarm::mapping
