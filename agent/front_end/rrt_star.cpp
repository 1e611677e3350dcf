#include "agent/front_end/rrt_star.hpp"

#include <nanoflann.hpp>

// nanoflann 1.4's dynamic index copies a sub-index whose bounding box is not yet set; GCC 12 flags it where
// it is inlined here.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <algorithm>
#include <cmath>
#include <limits>

namespace swarm::front_end {

namespace {

struct Node {
  Eigen::Vector2d p;
  int parent;
  double cost;  // path length from the root [m]
};

// nanoflann's dataset adaptor over the tree's nodes.
struct NodeCloud {
  const std::vector<Node>* nodes;
  std::size_t kdtree_get_point_count() const { return nodes->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*nodes)[i].p[static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexDynamicAdaptor<nanoflann::L2_Simple_Adaptor<double, NodeCloud>, NodeCloud, 2>;

}  // namespace

const char* statusName(PlanStatus s) {
  switch (s) {
    case PlanStatus::kSolved:
      return "solved";
    case PlanStatus::kTimedOut:
      return "timed out";
    case PlanStatus::kStartBlocked:
      return "start blocked";
    case PlanStatus::kGoalBlocked:
      return "goal blocked";
  }
  return "?";
}

RrtStar::RrtStar(const config::RrtParams& params, std::uint64_t seed, Variant variant)
    : params_(params), rng_(seed), variant_(variant) {}

bool RrtStar::edgeValid(const mapping::Clearance& map, const PlanRequest& request, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  if (!map.segmentFree2D(a, b)) return false;
  if (request.forbidden.empty()) return true;
  for (const Segment& piece : outsideCircle({a, b}, request.start, request.forbidden_exempt)) {
    if (crosses(piece, request.forbidden, request.forbidden_clearance)) return false;
  }
  return true;
}

Path2D RrtStar::shorten(const mapping::Clearance& map, const PlanRequest& request, const Path2D& path) {
  if (path.size() <= 2) return path;
  Path2D out = {path.front()};
  std::size_t i = 0;
  while (i + 1 < path.size()) {
    std::size_t j = path.size() - 1;
    while (j > i + 1 && !edgeValid(map, request, path[i], path[j])) --j;
    out.push_back(path[j]);
    i = j;
  }
  return out;
}

PlanResult RrtStar::plan(const mapping::Clearance& map, const PlanRequest& req) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const auto deadline =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(req.budget_ms));
  PlanResult result;
  auto finish = [&](PlanStatus s) {
    result.status = s;
    result.time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return result;
  };
  if (!map.free2D(req.goal)) return finish(PlanStatus::kGoalBlocked);
  // A vehicle inside the inflation (it drifted close to an obstacle) starts from the nearest free cell within
  // escape_radius; the first edge is the way out and is not checked against the inflation.
  Eigen::Vector2d root = req.start;
  if (!map.free2D(req.start)) {
    const mapping::GlobalGrid2D& g = map.grid();
    const Eigen::Vector2i c = g.cellOf(req.start);
    const int r = static_cast<int>(std::ceil(params_.escape_radius / g.cellSize()));
    double best = std::numeric_limits<double>::infinity();
    for (int dx = -r; dx <= r; ++dx) {
      for (int dy = -r; dy <= r; ++dy) {
        const Eigen::Vector2d q = g.centerOf(c + Eigen::Vector2i(dx, dy));
        const double d = (q - req.start).norm();
        if (d < best && d <= params_.escape_radius && !g.blocked(c + Eigen::Vector2i(dx, dy)) &&
            g.cell(g.cellOf(q)) != mapping::Cell::kOccupied) {
          best = d;
          root = q;
        }
      }
    }
    if (!std::isfinite(best)) return finish(PlanStatus::kStartBlocked);
    result.escaped = true;
  }
  auto withEscape = [&](Path2D path) {
    if (result.escaped) path.insert(path.begin(), req.start);
    return path;
  };
  if (edgeValid(map, req, root, req.goal)) {
    result.path = withEscape({root, req.goal});
    result.tree_length = pathLength(result.path);
    result.nodes = 1;
    return finish(PlanStatus::kSolved);
  }

  const mapping::GlobalGrid2D& grid = map.grid();
  const Eigen::Vector2d lo = grid.origin();
  const Eigen::Vector2d extent = Eigen::Vector2d(grid.width(), grid.height()) * grid.cellSize();
  const double gamma = 2.0 * std::sqrt(1.5 * extent.prod() / M_PI);

  std::vector<Node> nodes;
  nodes.reserve(static_cast<std::size_t>(std::min(params_.max_iterations, 20000)) + 1);
  std::vector<std::vector<int>> children(1);
  nodes.push_back({root, -1, 0.0});
  NodeCloud cloud{&nodes};
  KdTree tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.addPoints(0, 0);

  int goal_parent = -1;
  double goal_cost = std::numeric_limits<double>::infinity();
  int after_solution = 0;
  std::size_t hint_next = req.hint != nullptr ? 1 : 0;  // the hint's first point is (near) the start
  const bool star = variant_ == Variant::kRrtStar;
  std::vector<std::pair<std::size_t, double>> near;
  // Propagates a cost change down the subtree of `root`.
  auto propagate = [&](int subtree) {
    std::vector<int> stack = {subtree};
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      for (int c : children[static_cast<std::size_t>(n)]) {
        Node& child = nodes[static_cast<std::size_t>(c)];
        child.cost = nodes[static_cast<std::size_t>(n)].cost + (child.p - nodes[static_cast<std::size_t>(n)].p).norm();
        stack.push_back(c);
      }
    }
  };

  for (int it = 0; it < params_.max_iterations; ++it) {
    result.iterations = it + 1;
    if ((it & 15) == 15 && Clock::now() > deadline) break;
    // Sample: the hint's points first, then the goal with goal_bias, else uniform over the grid.
    Eigen::Vector2d s;
    if (req.hint != nullptr && hint_next < req.hint->size()) {
      s = (*req.hint)[hint_next++];
    } else if (rng_.uniform(0.0, 1.0) < params_.goal_bias) {
      s = req.goal;
    } else {
      s = lo + Eigen::Vector2d(rng_.uniform(0.0, extent.x()), rng_.uniform(0.0, extent.y()));
    }
    // Nearest, then steer.
    std::size_t nearest = 0;
    double nearest_d2 = 0;
    nanoflann::KNNResultSet<double> knn(1);
    knn.init(&nearest, &nearest_d2);
    tree.findNeighbors(knn, s.data(), nanoflann::SearchParams());
    const Eigen::Vector2d from = nodes[nearest].p;
    Eigen::Vector2d to = s;
    const double d = std::sqrt(nearest_d2);
    if (d < 1e-9) continue;
    if (d > params_.step) to = from + (s - from) * (params_.step / d);
    if (!map.free2D(to)) continue;
    // Choose the cheapest valid parent among the near nodes.
    const double n = static_cast<double>(nodes.size());
    const double r = star ? std::min(params_.rewire_radius, gamma * std::sqrt(std::log(n + 1) / (n + 1))) : 0.0;
    near.clear();
    if (r > 0) {
      nanoflann::RadiusResultSet<double, std::size_t> rs(r * r, near);
      tree.findNeighbors(rs, to.data(), nanoflann::SearchParams());
    }
    int parent = -1;
    double cost = std::numeric_limits<double>::infinity();
    if (edgeValid(map, req, from, to)) {
      parent = static_cast<int>(nearest);
      cost = nodes[nearest].cost + (to - from).norm();
    }
    for (const auto& [idx, d2] : near) {
      if (static_cast<int>(idx) == parent) continue;
      const double c = nodes[idx].cost + std::sqrt(d2);
      if (c < cost && edgeValid(map, req, nodes[idx].p, to)) {
        parent = static_cast<int>(idx);
        cost = c;
      }
    }
    if (parent < 0) continue;
    const int id = static_cast<int>(nodes.size());
    nodes.push_back({to, parent, cost});
    children.emplace_back();
    children[static_cast<std::size_t>(parent)].push_back(id);
    tree.addPoints(nodes.size() - 1, nodes.size() - 1);
    // Rewire the near nodes through the new one where that is shorter.
    for (const auto& [idx, d2] : near) {
      Node& m = nodes[idx];
      const double c = cost + std::sqrt(d2);
      if (c + 1e-9 < m.cost && static_cast<int>(idx) != parent && edgeValid(map, req, to, m.p)) {
        auto& siblings = children[static_cast<std::size_t>(m.parent)];
        siblings.erase(std::find(siblings.begin(), siblings.end(), static_cast<int>(idx)));
        m.parent = id;
        m.cost = c;
        children[static_cast<std::size_t>(id)].push_back(static_cast<int>(idx));
        propagate(static_cast<int>(idx));
      }
    }
    // Connect to the goal.
    const double to_goal = (req.goal - to).norm();
    if (to_goal <= params_.step && cost + to_goal < goal_cost && edgeValid(map, req, to, req.goal)) {
      goal_parent = id;
      goal_cost = cost + to_goal;
    }
    if (goal_parent >= 0 && (!star || after_solution++ >= params_.refine_iterations)) break;
  }
  result.nodes = static_cast<int>(nodes.size());
  if (keep_tree_) {
    for (const Node& node : nodes) {
      result.tree_nodes.push_back(node.p);
      result.tree_parents.push_back(node.parent);
    }
  }
  if (goal_parent < 0) return finish(PlanStatus::kTimedOut);
  Path2D raw = {req.goal};
  for (int i = goal_parent; i >= 0; i = nodes[static_cast<std::size_t>(i)].parent)
    raw.push_back(nodes[static_cast<std::size_t>(i)].p);
  std::reverse(raw.begin(), raw.end());
  result.path = withEscape(star ? shorten(map, req, raw) : raw);
  result.tree_length = pathLength(withEscape(raw));
  return finish(PlanStatus::kSolved);
}

}  // namespace swarm::front_end
