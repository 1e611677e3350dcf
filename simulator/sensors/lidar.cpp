#include "simulator/sensors/lidar.hpp"

#include <ode/ode.h>

#include <algorithm>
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

void Lidar::buildSectors(const Eigen::Vector3d& o, dxGeom* exclude) {
  sectors_.assign(kSectors, {});
  everywhere_.clear();
  unbounded_.clear();
  const int n = dSpaceGetNumGeoms(space_);
  for (int i = 0; i < n; ++i) {
    dGeomID g = dSpaceGetGeom(space_, i);
    if (g == exclude) continue;
    if (dGeomGetClass(g) == dPlaneClass) {
      unbounded_.push_back(g);
      continue;
    }
    dReal aabb[6];
    dGeomGetAABB(g, aabb);
    const Eigen::Vector3d lo(aabb[0], aabb[2], aabb[4]), hi(aabb[1], aabb[3], aabb[5]);
    const Eigen::Vector3d c = 0.5 * (lo + hi);
    const double radius = 0.5 * (hi - lo).norm();
    const double d = (c - o).norm();
    if (d - radius > params_.range_max) continue;  // out of range
    const double dxy = (c - o).head<2>().norm();
    if (dxy <= radius * 1.0001) {  // around the sensor (or straight above/below it): every direction
      everywhere_.push_back(g);
      continue;
    }
    const double centre = std::atan2(c.y() - o.y(), c.x() - o.x());
    const double half = std::asin(std::min(1.0, radius / dxy));
    const double width = 2.0 * M_PI / kSectors;
    const int first = static_cast<int>(std::floor((centre - half + M_PI) / width));
    const int last = static_cast<int>(std::floor((centre + half + M_PI) / width));
    for (int k = first; k <= last; ++k) sectors_[static_cast<std::size_t>(((k % kSectors) + kSectors) % kSectors)].push_back(g);
  }
}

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
  buildSectors(position, exclude);
  const double width = 2.0 * M_PI / kSectors;
  dContactGeom contact;
  for (std::size_t i = 0; i < directions_.size(); ++i) {
    const Eigen::Vector3d d = r * directions_[i];
    dGeomRaySet(ray_, position.x(), position.y(), position.z(), d.x(), d.y(), d.z());
    double range = std::numeric_limits<double>::infinity();
    auto test = [&](dGeomID g) {
      if (dCollide(ray_, g, 1, &contact, sizeof(dContactGeom)) > 0 && contact.depth < range) range = contact.depth;
    };
    for (dGeomID g : unbounded_) test(g);
    for (dGeomID g : everywhere_) test(g);
    // Every point a ray can hit in a bounding sphere has the ray's azimuth, so the ray's sector holds every
    // geom it can hit; a (near-)vertical ray can only hit geoms above or below the sensor: `everywhere_`.
    const int sector = std::clamp(static_cast<int>(std::floor((std::atan2(d.y(), d.x()) + M_PI) / width)), 0,
                                  kSectors - 1);
    for (dGeomID g : sectors_[static_cast<std::size_t>(sector)]) test(g);
    if (!std::isfinite(range) || range > params_.range_max) continue;
    if (params_.range_noise_sigma > 0.0) range += rng.normal(0.0, params_.range_noise_sigma);
    if (range < params_.range_min || range > params_.range_max) continue;
    if (!(static_cast<float>(range) > 0.0f)) continue;  // 0 means "no return" on the wire: no point either
    out.ranges[i] = static_cast<float>(range);
    out.points.push_back((position + range * d).cast<float>());
  }
}

}  // namespace swarm::sim
