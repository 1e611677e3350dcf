#include "agent/mapping/scan_filter.hpp"

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace swarm::mapping {

ScanFilter::ScanFilter(const config::MappingParams& params, double body_radius, double floor_z)
    : params_(params), body_radius_(body_radius), floor_z_(floor_z) {}

void ScanFilter::apply(const LidarScanData& scan, const std::vector<Eigen::Vector3d>& peers,
                       FilteredScan& out) const {
  out.origin = scan.sensor_position;
  out.hits.clear();
  out.free_ends.clear();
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
      const Eigen::Vector3d dir = scan.sensor_orientation * scan.direction(i / scan.azimuth_count, i % scan.azimuth_count);
      out.free_ends.push_back(origin + range_free * dir.cast<float>());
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
      continue;
    }
    if (p.z() < floor_z_ + 0.5 * params_.voxel) {
      ++out.dropped_floor;
      out.free_ends.push_back(p);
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
}

}  // namespace swarm::mapping
