#include "agent/front_end/priority_planner.hpp"

#include <algorithm>
#include <sstream>

namespace swarm::front_end {

double exemptRadius(const config::PlannerParams& params) { return 2.0 * params.rrt.crossing_clearance; }

PriorityPlanner::PriorityPlanner(const config::PlannerParams& params, std::uint64_t seed)
    : params_(params),
      rrt_(params.rrt, seed, params.front_end == "plain" ? RrtStar::Variant::kRrt : RrtStar::Variant::kRrtStar) {}

bool PriorityPlanner::relevant(std::uint32_t own_id, int own_priority, const Eigen::Vector2d& position,
                               const PeerPath& p) const {
  return p.id != own_id && p.path.size() >= 2 && higherPriority(p.priority, p.id, own_priority, own_id) &&
         (p.position - position).norm() < params_.d_che;
}

std::vector<Segment> PriorityPlanner::forbiddenOf(const PeerPath& peer, const Eigen::Vector2d& position) const {
  return clipToCircle(peer.path, position, params_.r_thr);
}

std::vector<std::uint32_t> PriorityPlanner::conflicts(std::uint32_t own_id, int own_priority,
                                                      const Eigen::Vector2d& position, const Path2D& path,
                                                      const std::vector<PeerPath>& peers) const {
  std::vector<std::uint32_t> out;
  if (!priorityMode()) return out;
  const std::vector<Segment> own = clipToAnnulus(path, position, exemptRadius(params_), params_.r_thr);
  for (const PeerPath& p : peers) {
    if (relevant(own_id, own_priority, position, p) &&
        crosses(own, forbiddenOf(p, position), params_.rrt.crossing_clearance)) {
      out.push_back(p.id);
    }
  }
  return out;
}

PriorityDecision PriorityPlanner::plan(const mapping::Clearance& map, std::uint32_t own_id, int own_priority,
                                       const Eigen::Vector2d& position, const Eigen::Vector2d& goal,
                                       const std::vector<PeerPath>& peers, double now, const Path2D* hint,
                                       const PeerPath* avoid) {
  PriorityDecision d;
  PlanRequest req;
  req.start = position;
  req.goal = goal;
  req.hint = hint;
  req.budget_ms = params_.frontend_budget_ms;
  req.forbidden_clearance = params_.rrt.crossing_clearance;
  req.forbidden_exempt = exemptRadius(params_);
  // Serving a lower-priority peer's request: try a path that leaves its path inside r_thr alone first.
  if (avoid != nullptr && priorityMode()) {
    PlanRequest a = req;
    a.forbidden = clipToCircle(avoid->path, position, params_.r_thr);
    a.hint = nullptr;
    a.budget_ms = 0.5 * req.budget_ms;
    d.plan = rrt_.plan(map, a);
    ++d.searches;
    if (d.plan.status == PlanStatus::kSolved) {
      d.reason = "re-planned for agent " + std::to_string(avoid->id);
      return d;
    }
    req.budget_ms -= d.plan.time_ms;
  }
  d.plan = rrt_.plan(map, req);
  ++d.searches;
  if (d.plan.status != PlanStatus::kSolved || !priorityMode()) {
    d.reason = statusName(d.plan.status);
    return d;
  }
  const std::vector<std::uint32_t> crossed = conflicts(own_id, own_priority, position, d.plan.path, peers);
  for (const PeerPath& p : peers) {
    if (std::find(crossed.begin(), crossed.end(), p.id) == crossed.end()) escalations_.erase(p.id);
  }
  if (crossed.empty()) {
    d.reason = "solved";
    return d;
  }
  d.conflict = true;
  // Search again with every relevant higher-priority piece inside r_thr forbidden.
  for (const PeerPath& p : peers) {
    if (relevant(own_id, own_priority, position, p)) {
      const std::vector<Segment> f = forbiddenOf(p, position);
      req.forbidden.insert(req.forbidden.end(), f.begin(), f.end());
    }
  }
  const PlanResult first = d.plan;
  double spent = first.time_ms;
  for (int a = 0; a < params_.rrt.attempts && spent < params_.frontend_budget_ms; ++a) {
    req.budget_ms = (params_.frontend_budget_ms - spent) / (params_.rrt.attempts - a);
    PlanResult r = rrt_.plan(map, req);
    ++d.searches;
    spent += r.time_ms;
    if (r.status == PlanStatus::kSolved) {
      d.plan = std::move(r);
      d.reason = "uncrossed the path of agent " + std::to_string(crossed.front()) + " inside r_thr";
      for (std::uint32_t id : crossed) escalations_.erase(id);
      return d;
    }
  }
  // No uncrossed path: escalate to the highest-priority peer in conflict, or yield to it.
  d.plan = first;
  d.resolved = false;
  const PeerPath* target = nullptr;
  for (const PeerPath& p : peers) {
    if (std::find(crossed.begin(), crossed.end(), p.id) == crossed.end()) continue;
    if (target == nullptr || higherPriority(p.priority, p.id, target->priority, target->id)) target = &p;
  }
  d.conflict_with = target->id;
  Escalation& e = escalations_[target->id];
  std::ostringstream why;
  if (e.count < params_.rrt.max_escalations) {
    if (now - e.last >= params_.rrt.escalation_interval) {
      ++e.count;
      e.last = now;
      d.ask_replan = target->id;
      d.conflict_path_version = target->version;
      d.escalation = static_cast<std::uint32_t>(e.count);
      why << "path of agent " << target->id << " crosses ours inside r_thr: asked it to re-plan (" << e.count << "/"
          << params_.rrt.max_escalations << ")";
    } else {
      why << "waiting for agent " << target->id << " to re-plan (request " << e.count << "/"
          << params_.rrt.max_escalations << ")";
    }
  } else {
    d.yielding_to = target->id;
    d.conflict_path_version = target->version;
    why << "yielding to agent " << target->id << ": its path still crosses ours inside r_thr after "
        << params_.rrt.max_escalations << " requests; the back end keeps us apart in time";
  }
  d.reason = why.str();
  return d;
}

}  // namespace swarm::front_end
