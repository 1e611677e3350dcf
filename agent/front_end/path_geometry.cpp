#include "agent/front_end/path_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace swarm::front_end {

namespace {

double cross2(const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); }

double pointSegmentDistance(const Eigen::Vector2d& p, const Segment& s) {
  const Eigen::Vector2d d = s.b - s.a;
  const double l2 = d.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - s.a).dot(d) / l2, 0.0, 1.0) : 0.0;
  return (s.a + t * d - p).norm();
}

bool intersect(const Segment& s, const Segment& t) {
  const Eigen::Vector2d r = s.b - s.a, q = t.b - t.a;
  const double den = cross2(r, q);
  if (std::abs(den) < 1e-12) return false;  // parallel: the distance test decides
  const double u = cross2(t.a - s.a, q) / den;
  const double v = cross2(t.a - s.a, r) / den;
  return u >= 0 && u <= 1 && v >= 0 && v <= 1;
}

}  // namespace

double pathLength(const Path2D& path) {
  double l = 0;
  for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
  return l;
}

std::vector<Segment> clipToCircle(const Path2D& path, const Eigen::Vector2d& c, double r) {
  std::vector<Segment> out;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d a = path[i - 1], d = path[i] - path[i - 1];
    // |a + t d - c|^2 = r^2
    const double A = d.squaredNorm(), B = 2 * d.dot(a - c), C = (a - c).squaredNorm() - r * r;
    if (A < 1e-18) continue;
    const double disc = B * B - 4 * A * C;
    if (disc <= 0) continue;
    const double sq = std::sqrt(disc);
    const double t0 = std::max(0.0, (-B - sq) / (2 * A)), t1 = std::min(1.0, (-B + sq) / (2 * A));
    if (t0 < t1) out.push_back({a + t0 * d, a + t1 * d});
  }
  return out;
}

std::vector<Segment> outsideCircle(const Segment& s, const Eigen::Vector2d& c, double r) {
  const Eigen::Vector2d d = s.b - s.a;
  const double A = d.squaredNorm(), B = 2 * d.dot(s.a - c), C = (s.a - c).squaredNorm() - r * r;
  const double disc = B * B - 4 * A * C;
  if (r <= 0 || A < 1e-18 || disc <= 0) return {s};
  const double sq = std::sqrt(disc);
  const double t0 = (-B - sq) / (2 * A), t1 = (-B + sq) / (2 * A);  // inside for t in (t0, t1)
  std::vector<Segment> out;
  if (t0 > 0) out.push_back({s.a, s.a + std::min(t0, 1.0) * d});
  if (t1 < 1) out.push_back({s.a + std::max(t1, 0.0) * d, s.b});
  return out;
}

std::vector<Segment> clipToAnnulus(const Path2D& path, const Eigen::Vector2d& c, double r_in, double r_out) {
  std::vector<Segment> out;
  for (const Segment& s : clipToCircle(path, c, r_out)) {
    for (const Segment& piece : outsideCircle(s, c, r_in)) out.push_back(piece);
  }
  return out;
}

double segmentDistance(const Segment& s, const Segment& t) {
  if (intersect(s, t)) return 0.0;
  return std::min({pointSegmentDistance(s.a, t), pointSegmentDistance(s.b, t), pointSegmentDistance(t.a, s),
                   pointSegmentDistance(t.b, s)});
}

bool crosses(const Segment& s, const std::vector<Segment>& b, double clearance) {
  for (const Segment& t : b) {
    if (clearance <= 0 ? intersect(s, t) : segmentDistance(s, t) < clearance) return true;
  }
  return false;
}

bool crosses(const std::vector<Segment>& a, const std::vector<Segment>& b, double clearance) {
  for (const Segment& s : a) {
    if (crosses(s, b, clearance)) return true;
  }
  return false;
}

Path2D aheadOf(const Path2D& path, const Eigen::Vector2d& position) {
  if (path.size() < 2) return path;
  std::size_t seg = 0;
  Eigen::Vector2d from = path.front();
  double best = 1e18;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d ab = path[i + 1] - path[i];
    const double len2 = ab.squaredNorm();
    const double s = len2 > 0 ? std::clamp((position - path[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d q = path[i] + s * ab;
    if ((q - position).squaredNorm() < best) {
      best = (q - position).squaredNorm();
      seg = i;
      from = q;
    }
  }
  Path2D out{from};
  out.insert(out.end(), path.begin() + static_cast<std::ptrdiff_t>(seg) + 1, path.end());
  if (out.size() == 1) out.push_back(path.back());
  // The closest point may be a corner: no zero-length first segment.
  if (out.size() > 2 && (out[1] - out[0]).norm() < 1e-9) out.erase(out.begin());
  return out;
}

}  // namespace swarm::front_end
