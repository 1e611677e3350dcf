#include "simulator/report/shortest_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace swarm::sim {
namespace {

using Vec2 = Eigen::Vector2d;

constexpr double kTouch = 1e-7;     // a shape's boundary may be touched within this [m]
constexpr double kArcStep = 0.02;   // arcs are checked every this many radians
constexpr double kArcSample = 0.1;  // ... and drawn with points about this far apart [m]

// A grown obstacle: a disk, or a rectangle with rounded corners (half extents, corner radius).
struct Shape {
  bool disk = true;
  Vec2 centre = Vec2::Zero();
  double radius = 0.0;                        // disk radius, or the rounding radius
  Vec2 half = Vec2::Zero();                   // rectangle half extents (before rounding)
  Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();  // bounding box of the grown shape

  // Signed distance from p to the grown shape's boundary (negative inside).
  double distance(const Vec2& p) const {
    if (disk) return (p - centre).norm() - radius;
    const Vec2 q = (p - centre).cwiseAbs() - half;
    return q.cwiseMax(0.0).norm() + std::min(std::max(q.x(), q.y()), 0.0) - radius;
  }
};

double segmentPointDistance(const Vec2& a, const Vec2& b, const Vec2& p) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool segmentsIntersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a), d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

// Distance between segment ab and the shape's core (the disk's centre point, or the unrounded rectangle).
double segmentCoreDistance(const Shape& s, const Vec2& a, const Vec2& b) {
  if (s.disk) return segmentPointDistance(a, b, s.centre);
  const Vec2 c[4] = {s.centre + Vec2(-s.half.x(), -s.half.y()), s.centre + Vec2(s.half.x(), -s.half.y()),
                     s.centre + Vec2(s.half.x(), s.half.y()), s.centre + Vec2(-s.half.x(), s.half.y())};
  const Vec2 q = (a - s.centre).cwiseAbs() - s.half;
  if (q.x() <= 0 && q.y() <= 0) return 0.0;  // a inside the rectangle
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i) {
    const Vec2& p = c[i];
    const Vec2& r = c[(i + 1) % 4];
    if (segmentsIntersect(a, b, p, r)) return 0.0;
    best =
        std::min({best, segmentPointDistance(a, b, p), segmentPointDistance(p, r, a), segmentPointDistance(p, r, b)});
  }
  return best;
}

struct Circle {
  Vec2 c;
  double r;
};

struct Graph {
  std::vector<Vec2> point;
  std::vector<int> circle;  // -1: start or goal
  std::vector<std::vector<std::pair<int, double>>> edges;
  int add(const Vec2& p, int on) {
    point.push_back(p);
    circle.push_back(on);
    edges.emplace_back();
    return static_cast<int>(point.size()) - 1;
  }
  void link(int a, int b, double w) {
    edges[static_cast<std::size_t>(a)].push_back({b, w});
    edges[static_cast<std::size_t>(b)].push_back({a, w});
  }
};

class Planner {
 public:
  Planner(std::vector<Shape> shapes, const Bounds& bounds, double inset)
      : shapes_(std::move(shapes)),
        lo_(bounds.min.head<2>() + Vec2::Constant(inset)),
        hi_(bounds.max.head<2>() - Vec2::Constant(inset)) {
    for (std::size_t i = 0; i < shapes_.size(); ++i) {
      const Shape& s = shapes_[i];
      if (s.disk) {
        circles_.push_back({s.centre, s.radius});
        owner_.push_back(i);
      } else {
        for (int sx : {-1, 1}) {
          for (int sy : {-1, 1}) {
            circles_.push_back({s.centre + Vec2(sx * s.half.x(), sy * s.half.y()), s.radius});
            owner_.push_back(i);
          }
        }
      }
    }
  }

  bool inBounds(const Vec2& p) const {
    return p.x() >= lo_.x() - kTouch && p.y() >= lo_.y() - kTouch && p.x() <= hi_.x() + kTouch &&
           p.y() <= hi_.y() + kTouch;
  }
  bool pointFree(const Vec2& p) const {
    if (!inBounds(p)) return false;
    for (const Shape& s : shapes_) {
      if (s.distance(p) < -kTouch) return false;
    }
    return true;
  }
  bool segmentFree(const Vec2& a, const Vec2& b) const {
    if (!inBounds(a) || !inBounds(b)) return false;  // the bounds are convex
    const Vec2 lo = a.cwiseMin(b), hi = a.cwiseMax(b);
    for (const Shape& s : shapes_) {
      if ((lo.array() > s.hi.array()).any() || (hi.array() < s.lo.array()).any()) continue;
      if (segmentCoreDistance(s, a, b) < s.radius - kTouch) return false;
    }
    return true;
  }
  // The arc on circle k from angle t0 counter-clockwise by sweep (radians).
  bool arcFree(int k, double t0, double sweep) const {
    const Circle& c = circles_[static_cast<std::size_t>(k)];
    const int n = std::max(2, static_cast<int>(std::ceil(sweep / kArcStep)));
    for (int i = 0; i <= n; ++i) {
      const double t = t0 + sweep * i / n;
      const Vec2 p = c.c + c.r * Vec2(std::cos(t), std::sin(t));
      if (!inBounds(p)) return false;
      for (std::size_t j = 0; j < shapes_.size(); ++j) {
        const Shape& s = shapes_[j];
        if ((p.array() > s.hi.array() + kTouch).any() || (p.array() < s.lo.array() - kTouch).any()) continue;
        if (s.distance(p) < -1e-6) return false;
      }
    }
    return true;
  }

  std::optional<ShortestPath> solve(const Vec2& start, const Vec2& goal) {
    if (!pointFree(start) || !pointFree(goal)) return std::nullopt;
    if (segmentFree(start, goal)) return ShortestPath{(goal - start).norm(), {start, goal}};
    Graph g;
    const int s = g.add(start, -1), t = g.add(goal, -1);
    std::vector<std::vector<int>> on(circles_.size());  // tangent points per circle
    // A new node (na or nb < 0) is a tangent point on circle ca or cb; start and goal come as nodes (circle -1).
    auto tryEdge = [&](const Vec2& a, int ca, const Vec2& b, int cb, int na = -1, int nb = -1) {
      if (!segmentFree(a, b)) return;
      if (na < 0) {
        if (!pointFree(a)) return;
        na = g.add(a, ca);
        if (ca >= 0) on[static_cast<std::size_t>(ca)].push_back(na);
      }
      if (nb < 0) {
        if (!pointFree(b)) return;
        nb = g.add(b, cb);
        if (cb >= 0) on[static_cast<std::size_t>(cb)].push_back(nb);
      }
      g.link(na, nb, (a - b).norm());
    };
    // Start and goal to every circle.
    for (const auto& [node, p] : {std::pair<int, Vec2>{s, start}, std::pair<int, Vec2>{t, goal}}) {
      for (std::size_t k = 0; k < circles_.size(); ++k) {
        const Circle& c = circles_[k];
        const Vec2 d = p - c.c;
        const double dist = d.norm();
        if (dist <= c.r) continue;
        const double theta = std::atan2(d.y(), d.x()), alpha = std::acos(c.r / dist);
        for (double sgn : {-1.0, 1.0}) {
          const Vec2 q = c.c + c.r * Vec2(std::cos(theta + sgn * alpha), std::sin(theta + sgn * alpha));
          tryEdge(p, -1, q, static_cast<int>(k), node, -1);
        }
      }
    }
    // Every pair of circles: the outer and the inner tangents (n . (c2 - c1) = delta, see the header).
    for (std::size_t i = 0; i < circles_.size(); ++i) {
      for (std::size_t j = i + 1; j < circles_.size(); ++j) {
        const Circle &a = circles_[i], &b = circles_[j];
        const Vec2 d = b.c - a.c;
        const double dist = d.norm();
        if (dist < 1e-12) continue;
        const Vec2 u = d / dist, perp(-u.y(), u.x());
        for (bool inner : {false, true}) {
          const double delta = inner ? -(a.r + b.r) : b.r - a.r;
          if (std::abs(delta) > dist) continue;
          const double along = delta / dist, side = std::sqrt(std::max(0.0, 1.0 - along * along));
          for (double sgn : {-1.0, 1.0}) {
            const Vec2 n = along * u + sgn * side * perp;
            const Vec2 pa = a.c - a.r * n;
            const Vec2 pb = inner ? Vec2(b.c + b.r * n) : Vec2(b.c - b.r * n);
            tryEdge(pa, static_cast<int>(i), pb, static_cast<int>(j));
          }
        }
      }
    }
    // Arcs between neighbouring tangent points on each circle.
    for (std::size_t k = 0; k < circles_.size(); ++k) {
      std::vector<std::pair<double, int>> around;
      for (int node : on[k]) {
        const Vec2 d = g.point[static_cast<std::size_t>(node)] - circles_[k].c;
        around.push_back({std::atan2(d.y(), d.x()), node});
      }
      if (around.size() < 2) continue;
      std::sort(around.begin(), around.end());
      for (std::size_t m = 0; m < around.size(); ++m) {
        const auto& [t0, a] = around[m];
        const auto& [t1_raw, b] = around[(m + 1) % around.size()];
        const double sweep = m + 1 < around.size() ? t1_raw - t0 : t1_raw + 2 * M_PI - t0;
        if (sweep <= 0 || !arcFree(static_cast<int>(k), t0, sweep)) continue;
        g.link(a, b, circles_[k].r * sweep);
      }
    }
    // Dijkstra.
    const std::size_t n = g.point.size();
    std::vector<double> dist(n, std::numeric_limits<double>::infinity());
    std::vector<int> prev(n, -1);
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    dist[static_cast<std::size_t>(s)] = 0.0;
    queue.push({0.0, s});
    while (!queue.empty()) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist[static_cast<std::size_t>(v)]) continue;
      if (v == t) break;
      for (const auto& [w, len] : g.edges[static_cast<std::size_t>(v)]) {
        if (d + len < dist[static_cast<std::size_t>(w)]) {
          dist[static_cast<std::size_t>(w)] = d + len;
          prev[static_cast<std::size_t>(w)] = v;
          queue.push({d + len, w});
        }
      }
    }
    if (!std::isfinite(dist[static_cast<std::size_t>(t)])) return std::nullopt;
    std::vector<int> nodes;
    for (int v = t; v >= 0; v = prev[static_cast<std::size_t>(v)]) nodes.push_back(v);
    std::reverse(nodes.begin(), nodes.end());
    ShortestPath out;
    out.length = dist[static_cast<std::size_t>(t)];
    out.points.push_back(start);
    for (std::size_t m = 1; m < nodes.size(); ++m) {
      const int a = nodes[m - 1], b = nodes[m];
      const int ca = g.circle[static_cast<std::size_t>(a)], cb = g.circle[static_cast<std::size_t>(b)];
      if (ca >= 0 && ca == cb) {  // an arc: sample it
        const Circle& c = circles_[static_cast<std::size_t>(ca)];
        const Vec2 da = g.point[static_cast<std::size_t>(a)] - c.c, db = g.point[static_cast<std::size_t>(b)] - c.c;
        double sweep = std::atan2(cross(da, db), da.dot(db));  // signed, the short way
        const double t0 = std::atan2(da.y(), da.x());
        const int pieces = std::max(1, static_cast<int>(std::ceil(std::abs(sweep) * c.r / kArcSample)));
        for (int i = 1; i < pieces; ++i) {
          const double th = t0 + sweep * i / pieces;
          out.points.push_back(c.c + c.r * Vec2(std::cos(th), std::sin(th)));
        }
      }
      out.points.push_back(g.point[static_cast<std::size_t>(b)]);
    }
    return out;
  }

 private:
  std::vector<Shape> shapes_;
  Vec2 lo_, hi_;
  std::vector<Circle> circles_;
  std::vector<std::size_t> owner_;  // circle -> shape
};

}  // namespace

std::optional<ShortestPath> shortestPath2D(const std::vector<Obstacle>& obstacles, const Bounds& bounds,
                                           const ShortestPathQuery& q) {
  std::vector<Shape> shapes;
  for (const Obstacle& o : obstacles) {
    const double half_height = o.shape == Obstacle::Shape::kBox ? 0.5 * o.size.z() : 0.5 * o.height;
    if (o.center.z() + half_height < q.z_low || o.center.z() - half_height > q.z_high) continue;
    Shape s;
    s.centre = o.center.head<2>();
    if (o.shape == Obstacle::Shape::kCylinder) {
      s.disk = true;
      s.radius = o.radius + q.grow;
      s.lo = s.centre - Vec2::Constant(s.radius);
      s.hi = s.centre + Vec2::Constant(s.radius);
    } else {
      s.disk = false;
      s.half = 0.5 * o.size.head<2>();
      s.radius = q.grow;
      s.lo = s.centre - s.half - Vec2::Constant(s.radius);
      s.hi = s.centre + s.half + Vec2::Constant(s.radius);
    }
    shapes.push_back(s);
  }
  return Planner(std::move(shapes), bounds, q.inset).solve(q.start, q.goal);
}

ShortestPathQuery queryFor(const Scenario& sc, const AgentSpec& a, double clearance) {
  ShortestPathQuery q;
  q.start = a.start.head<2>();
  q.goal = a.goal.head<2>();
  const double r = sc.vehicle.radius;
  q.z_low = std::min(a.start.z(), a.goal.z()) - r;
  q.z_high = std::max(a.start.z(), a.goal.z()) + r;
  q.grow = r + clearance;
  q.inset = r;
  return q;
}

}  // namespace swarm::sim
