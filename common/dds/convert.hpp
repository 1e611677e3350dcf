#pragma once
// Conversions between the IDL's small types and Eigen, for the node layers (the only code that sees both).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

#include "idl/common.h"

namespace swarm::dds {

inline Vec3 toIdl(const Eigen::Vector3d& e) {
  Vec3 v;
  v.x(e.x());
  v.y(e.y());
  v.z(e.z());
  return v;
}

inline Quat toIdl(const Eigen::Quaterniond& q) {
  Quat o;
  o.w(q.w());
  o.x(q.x());
  o.y(q.y());
  o.z(q.z());
  return o;
}

inline Eigen::Vector3d toEigen(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
inline Eigen::Quaterniond toEigen(const Quat& q) { return {q.w(), q.x(), q.y(), q.z()}; }

inline bool finite(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }
inline bool finite(const Quat& q) {
  return std::isfinite(q.w()) && std::isfinite(q.x()) && std::isfinite(q.y()) && std::isfinite(q.z());
}

}  // namespace swarm::dds
