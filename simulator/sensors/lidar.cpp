#include "simulator/sensors/lidar.hpp"

#include <ode/ode.h>

#include <cmath>
#include <limits>

namespace swarm::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

struct RayQuery {
  dGeomID exclude;
  double best;
};

void rayCallback(void* data, dGeomID ray, dGeomID other) {
  auto* q = static_cast<RayQuery*>(data);
  if (other == q->exclude) return;
  dContactGeom c;
  if (dCollide(ray, other, 1, &c, sizeof(dContactGeom)) > 0 && c.depth < q->best) q->best = c.depth;
}

}  // namespace

Lidar::Lidar(const config::LidarParams& params, dxSpace* space) : params_(params), space_(space) {
  ray_ = dCreateRay(nullptr, params_.range_max);  // not in the space: it is collided against it
  dGeomRaySetClosestHit(ray_, 1);
  LidarScanData geometry;
  geometry.channels = params_.channels;
  geometry.azimuth_count = params_.azimuthCount();
  geometry.elevation_min = params_.elevation_min_deg * kDegToRad;
  geometry.elevation_max = params_.elevation_max_deg * kDegToRad;
  geometry.azimuth_step = params_.azimuth_step_deg * kDegToRad;
  directions_.reserve(static_cast<std::size_t>(geometry.channels * geometry.azimuth_count));
  for (int c = 0; c < geometry.channels; ++c) {
    for (int a = 0; a < geometry.azimuth_count; ++a) directions_.push_back(geometry.direction(c, a));
  }
}

Lidar::~Lidar() { dGeomDestroy(ray_); }

double Lidar::castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d, dxGeom* exclude) {
  dGeomRaySet(ray_, o.x(), o.y(), o.z(), d.x(), d.y(), d.z());
  RayQuery q{exclude, std::numeric_limits<double>::infinity()};
  dSpaceCollide2(ray_, reinterpret_cast<dGeomID>(space_), &q, &rayCallback);
  return q.best <= params_.range_max ? q.best : std::numeric_limits<double>::infinity();
}

void Lidar::scan(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation, dxGeom* exclude, Rng& rng,
                 LidarScanData& out) {
  out.sensor_position = position;
  out.sensor_orientation = orientation;
  out.channels = params_.channels;
  out.azimuth_count = params_.azimuthCount();
  out.elevation_min = params_.elevation_min_deg * kDegToRad;
  out.elevation_max = params_.elevation_max_deg * kDegToRad;
  out.azimuth_step = params_.azimuth_step_deg * kDegToRad;
  out.range_min = params_.range_min;
  out.range_max = params_.range_max;
  out.ranges.assign(directions_.size(), 0.0f);
  out.points.clear();
  out.points.reserve(directions_.size());
  const Eigen::Matrix3d r = orientation.toRotationMatrix();
  for (std::size_t i = 0; i < directions_.size(); ++i) {
    const Eigen::Vector3d d = r * directions_[i];
    double range = castRay(position, d, exclude);
    if (!std::isfinite(range)) continue;
    if (params_.range_noise_sigma > 0.0) range += rng.normal(0.0, params_.range_noise_sigma);
    if (range < params_.range_min || range > params_.range_max) continue;
    out.ranges[i] = static_cast<float>(range);
    out.points.push_back((position + range * d).cast<float>());
  }
}

}  // namespace swarm::sim
