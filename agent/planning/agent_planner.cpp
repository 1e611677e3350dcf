#include "agent/planning/agent_planner.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/core/timing_stats.hpp"

namespace swarm::planning {
namespace {

constexpr double kProgressStep = 0.5;         // getting this much closer to the goal counts as progress [m]
constexpr double kHeartbeatPeriod = 5.0;      // swarm/priority heartbeat [s]
constexpr double kPeerRangeMargin = 3.0;      // peers farther than the horizon's reach plus this are ignored [m]
constexpr double kTrajectoryTolerance = 0.5;  // a peer this far (beyond its sigma) off its trajectory is not on it [m]
constexpr double kSameTick = 1e-6;            // two commits closer than this in sim time are simultaneous [s]
constexpr double kTickAllowance = 0.1;        // a down peer's last pose may be this much older than its last command [s]
constexpr double kMaxDownReach = 3.0;         // a down peer's keep-out is at most this [m]

Eigen::Vector2d xy(const Eigen::Vector3d& p) { return p.head<2>(); }

}  // namespace

AgentPlanner::AgentPlanner(const config::PlannerParams& params, const AgentGoal& me, std::uint64_t seed,
                           const PeerFailsafe& failsafe)
    : params_(params), me_(me), failsafe_(failsafe), front_end_(params, seed), horizon_(params) {}

// The first replan slot of this agent at least half a period after `time` (a triggered run in between moves
// the periodic ones no closer than that).
double AgentPlanner::nextSlot(double time) const {
  const double period = 1.0 / params_.replan_rate_hz;
  const double k = std::ceil((time + 0.5 * period - me_.replan_offset) / period - 1e-9);
  return me_.replan_offset + k * period;
}

// Every peer within reach, as the back end sees it: its last trajectory (after its end it rests there: a
// peer holding at its goal publishes no more), or with none yet, where it is. The keep-out grows once the
// peer itself has gone silent. A trajectory that no longer explains the peer (older than the timeout, with the
// peer's pose off it: its newer ones are late or lost, or it stopped sharing them) is uncertain: the peer is
// kept clear of where it is, by as far as it can get before our next replan. A peer going down or uncertain
// makes the back end re-plan at once.
std::vector<back_end::PeerTrajectory> AgentPlanner::peerTrajectories(const PlanningInput& in, std::string& log) {
  std::vector<back_end::PeerTrajectory> out;
  const config::BackEndParams& o = params_.optimizer;
  const double horizon_s = o.horizon_segments * params_.knot_interval;
  const double reach = 2.0 * params_.v_max * horizon_s + params_.d_uav + kPeerRangeMargin;
  for (const PeerState& p : *in.peers) {
    const bool has_trajectory = p.trajectory.version > 0 && !p.trajectory.spline.empty();
    if (p.stamp < 0 && !has_trajectory) continue;  // never heard
    // Where it is: its pose, or (no pose yet) its trajectory now.
    const Eigen::Vector3d where = p.stamp >= 0 ? p.position : p.trajectory.spline.evaluate(in.time);
    if ((where - in.position).norm() > reach) continue;
    back_end::PeerTrajectory t;
    t.id = p.id;
    if (!p.live) {
      // Counted out by the world: no longer flying its trajectory. It kept its last command (rotor speeds) for
      // the failsafe timeout after its last pose, so it went on at its velocity, give or take what that thrust
      // adds (a_max at most); there the world's failsafe holds it, then lands it straight down.
      const double ts = failsafe_.timeout_s + kTickAllowance;
      const Eigen::Vector3d hold = where + p.velocity * ts;
      t.extra_keep_out = std::min(o.peer_margin + p.position_sigma + 0.5 * params_.a_max * ts * ts, kMaxDownReach);
      t.spline = back_end::hoverSpline(hold, in.time, params_.knot_interval);
      out.push_back(std::move(t));
      continue;
    }
    const double heard = p.stamp >= 0 ? p.stamp : p.trajectory.stamp;
    const double silent = in.time - heard;
    t.extra_keep_out = back_end::peerKeepOut(o, p.position_sigma, silent);
    const double age = in.time - p.trajectory.stamp;
    bool uncertain = false;
    double off = 0.0;
    if (params_.off_trajectory_handling && has_trajectory && p.stamp >= 0 && age > o.trajectory_timeout) {
      const UniformBSpline& s = p.trajectory.spline;
      off = (s.evaluate(std::clamp(p.stamp, s.startTime(), s.endTime())) - p.position).norm();
      uncertain = off > kTrajectoryTolerance + p.position_sigma;
    }
    // (A fresh trajectory, too, takes it off the list: a restarted peer's first one, say.)
    const auto known = std::find(uncertain_.begin(), uncertain_.end(), p.id);
    if (uncertain && known == uncertain_.end()) {
      uncertain_.push_back(p.id);
      need_backend_ = true;  // what we planned against no longer holds: re-plan now
      std::ostringstream why;
      why.precision(2);
      why << "agent " << p.id << "'s trajectory is " << age << " s old and its pose " << off
          << " m off it: keeping clear of where it is";
      log += (log.empty() ? "" : "; ") + why.str();
    } else if (!uncertain && known != uncertain_.end()) {
      uncertain_.erase(known);
    }
    if (uncertain) {
      // Its pose is fresh, only where it goes is unknown: as far as it can get before our next replan.
      const double ts = 1.0 / params_.replan_rate_hz;
      t.extra_keep_out += std::min(p.velocity.norm() * ts + 0.5 * params_.a_max * ts * ts, kMaxDownReach);
      t.spline = back_end::hoverSpline(where, in.time, params_.knot_interval);
    } else {
      t.spline = has_trajectory ? p.trajectory.spline : back_end::hoverSpline(where, in.time, params_.knot_interval);
    }
    out.push_back(std::move(t));
  }
  return out;
}

std::string AgentPlanner::newPeerConflict(const PlanningInput& in, const std::vector<back_end::PeerTrajectory>& peers,
                                          std::string& log) {
  std::string conflict;
  for (const PeerState& p : *in.peers) {
    auto seen = std::find_if(trajectories_seen_.begin(), trajectories_seen_.end(),
                             [&](const auto& s) { return s.first == p.id; });
    if (seen == trajectories_seen_.end()) seen = trajectories_seen_.insert(seen, {p.id, 0});
    if (seen->second == p.trajectory.version) continue;
    seen->second = p.trajectory.version;
    const auto t =
        std::find_if(peers.begin(), peers.end(), [&](const back_end::PeerTrajectory& q) { return q.id == p.id; });
    if (t == peers.end() || !horizon_.hasTrajectory() || !conflict.empty()) continue;
    const UniformBSpline& own = horizon_.trajectory();
    const double closest = back_end::closestApproach(own, *t, in.time, own.endTime());
    if (closest >= back_end::requiredSeparation(params_, *t)) continue;
    // Check-recheck: who moves. A trajectory committed before ours reached us late (ours never saw it), and a
    // braking peer cannot move: we re-plan. One committed after ours is the peer's to fix (it re-plans when
    // ours reaches it, by this same rule). Committed at the same tick: the lower-priority agent re-plans.
    std::ostringstream why;
    why.precision(2);
    why << "agent " << p.id << "'s new trajectory comes within " << closest << " m of ours";
    const double dt = p.trajectory.stamp - committed_at_;
    // (Each side sizes the peer's keep-out from its own view of it: when those differ, the agent that keeps
    // its trajectory may not see the conflict; its next periodic replan, half a period later at most, does.)
    const bool ours_to_fix = dt < -kSameTick || p.trajectory.emergency ||
                             (dt <= kSameTick && front_end::higherPriority(p.priority, p.id, me_.priority, me_.id));
    if (ours_to_fix) {
      conflict = why.str();
    } else {
      log += (log.empty() ? "" : "; ") + why.str() + " (committed after ours: agent " + std::to_string(p.id) +
             " re-plans)";
    }
  }
  return conflict;
}

PriorityMessage AgentPlanner::message(PriorityKind kind, std::uint32_t target, double time) const {
  PriorityMessage m;
  m.from = me_.id;
  m.level = me_.priority;
  m.kind = kind;
  m.target = target;
  m.stamp = time;
  return m;
}

// The path from the vehicle on: the first free point of the path near the vehicle (it may sit inside the
// inflation next to an obstacle it is passing), then every segment after it.
bool AgentPlanner::blockedAhead(const mapping::Clearance& map, const Eigen::Vector2d& position) const {
  if (path2d_.size() < 2) return false;
  front_end::Path2D ahead = front_end::aheadOf(path2d_, position);
  // Step out of the inflation along the path (at most escape_radius).
  Eigen::Vector2d& from = ahead.front();
  const double first = (ahead[1] - from).norm();
  const Eigen::Vector2d dir = first > 1e-9 ? Eigen::Vector2d((ahead[1] - from) / first) : Eigen::Vector2d::Zero();
  for (double s = 0.0; !map.free2D(from) && s < std::min(first, params_.rrt.escape_radius);
       s += 0.5 * params_.grid_cell) {
    from += 0.5 * params_.grid_cell * dir;
  }
  for (std::size_t i = 0; i + 1 < ahead.size(); ++i) {
    if (!map.segmentFree2D(ahead[i], ahead[i + 1])) return true;
  }
  return false;
}

std::string AgentPlanner::frontEndTrigger(const PlanningInput& in, const std::vector<front_end::PeerPath>& peers) {
  const double since = in.time - last_frontend_;
  const double period = 1.0 / params_.replan_rate_hz;
  // A search that failed is tried again at the replan rate, not at every tick.
  if (path2d_.empty()) return since >= period ? "first path" : std::string();
  if (frozen_path_) return {};  // a frozen front end takes its path once and never again
  if (!requests_.empty() && (fresh_request_ || since >= period)) {
    return "agent " + std::to_string(requests_.front()) + " asked us to re-plan";
  }
  if (since < period) return {};
  if (waiting_on_) {
    for (const front_end::PeerPath& p : peers) {
      if (p.id == *waiting_on_ && p.version != waiting_on_version_) {
        return "agent " + std::to_string(p.id) + " has a new path";
      }
    }
    if (since >= params_.rrt.escalation_interval) return "still in conflict with agent " + std::to_string(*waiting_on_);
  }
  if (blocked_) return "an obstacle blocks the path";
  if (front_end_.priorityMode()) {
    const std::vector<std::uint32_t> crossed = front_end_.conflicts(
        me_.id, me_.priority, xy(in.position), front_end::aheadOf(path2d_, xy(in.position)), peers);
    for (std::uint32_t id : crossed) {
      // A crossing we already escalated about or yield to waits for that peer's next path (or the
      // escalation interval, above); any other is new: it came into the circle, or the peer re-planned.
      const auto p = std::find_if(peers.begin(), peers.end(), [&](const front_end::PeerPath& q) { return q.id == id; });
      const auto seen =
          std::find_if(checked_against_.begin(), checked_against_.end(), [&](const auto& c) { return c.first == id; });
      const bool announced =
          (waiting_on_ == id || yielding_to_ == id) && seen != checked_against_.end() && seen->second == p->version;
      if (!announced) return "new crossing with the path of agent " + std::to_string(id) + " inside r_thr";
    }
  }
  if (in.following && in.time - best_distance_time_ > params_.rrt.progress_timeout) return "no progress";
  return {};
}

void AgentPlanner::runFrontEnd(const PlanningInput& in, const std::vector<front_end::PeerPath>& peers,
                               const std::string& trigger, PlanningOutput& out) {
  const double c0 = threadCpuMs();
  last_frontend_ = in.time;
  const bool fresh = trigger == "no progress";  // a new search, not a repair of the old path
  const front_end::PeerPath* avoid = nullptr;   // the first requester's path (the search avoids one)
  for (const front_end::PeerPath& p : peers) {
    if (!requests_.empty() && p.id == requests_.front()) avoid = &p;
  }
  fresh_request_ = false;
  front_end::PriorityDecision d;
  if (frozen_path_) {
    d.plan.status = front_end::PlanStatus::kSolved;
    d.plan.path = *frozen_path_;
    d.reason = "frozen guidance";
  } else {
    d = front_end_.plan(*in.map, me_.id, me_.priority, xy(in.position), xy(me_.goal), peers, in.time,
                        fresh || path2d_.empty() ? nullptr : &path2d_, avoid);
  }
  ++replans_;
  last_frontend_run_ = {in.time, trigger, d};
  if (fresh) best_distance_time_ = in.time;
  std::ostringstream log;
  log << "front end (" << trigger << "): " << d.reason;
  if (d.plan.status == front_end::PlanStatus::kSolved) {
    path2d_ = d.plan.path;
    blocked_ = false;
    best_distance_ = 1e18;  // progress is measured along the new path from the next step on
    path_.version += 1;
    path_.priority = me_.priority;
    path_.altitude = me_.goal.z();
    path_.waypoints.clear();
    for (const Eigen::Vector2d& p : path2d_) path_.waypoints.emplace_back(p.x(), p.y(), me_.goal.z());
    path_.waypoints.back() = me_.goal;
    path_.goal = me_.goal;
    path_.reaches_goal = true;
    path_.stamp = in.time;
    out.path = path_;
    need_backend_ = true;
    log << "; path v" << path_.version << ", " << path2d_.size() << " points, " << front_end::pathLength(path2d_)
        << " m";
    checked_against_.clear();
    for (const front_end::PeerPath& p : peers) checked_against_.emplace_back(p.id, p.version);
  } else if (blocked_) {
    log << "; holding before the obstacle";
  }
  // Requests are answered once served (a failed search keeps them for the next try).
  if (d.plan.status == front_end::PlanStatus::kSolved) {
    for (std::uint32_t requester : requests_) {
      PriorityMessage m = message(PriorityKind::kReplanDone, requester, in.time);
      m.conflict_path_version = path_.version;
      m.reason = d.reason;
      out.messages.push_back(m);
    }
    requests_.clear();
  }
  waiting_on_.reset();
  yielding_to_.reset();
  detail_.clear();
  if (d.ask_replan) {
    PriorityMessage m = message(PriorityKind::kReplanRequest, *d.ask_replan, in.time);
    m.conflict_path_version = d.conflict_path_version;
    m.escalation = d.escalation;
    m.reason = d.reason;
    out.messages.push_back(m);
  }
  if (d.conflict_with && !d.yielding_to) {
    // Asked now or earlier: wait for the answer (a new path of that peer), re-asking at the interval.
    for (const front_end::PeerPath& p : peers) {
      if (p.id == *d.conflict_with) {
        waiting_on_ = p.id;
        waiting_on_version_ = p.version;
      }
    }
    detail_ = d.reason;
  }
  if (d.yielding_to) {
    yielding_to_ = d.yielding_to;
    PriorityMessage m = message(PriorityKind::kYield, *d.yielding_to, in.time);
    m.conflict_path_version = d.conflict_path_version;
    m.reason = d.reason;
    out.messages.push_back(m);
    detail_ = d.reason;
  }
  if (d.plan.status != front_end::PlanStatus::kSolved) detail_ = "no path to the goal: " + d.reason;
  out.frontend_ms = threadCpuMs() - c0;
  out.log += log.str();
}

void AgentPlanner::runBackEnd(const PlanningInput& in, const std::vector<back_end::PeerTrajectory>& peers,
                              PlanningOutput& out) {
  in.map->refreshField();  // the last scan's mapping work, not the back end's: outside its timing
  const double c0 = threadCpuMs();
  next_backend_ = nextSlot(in.time);
  need_backend_ = false;
  if (!in.following) horizon_.reset(in.time, in.position, in.velocity);  // braking: start over from here

  back_end::HorizonInput h;
  h.time = in.time;
  h.position = in.position;
  h.velocity = in.velocity;
  // Guidance: the path, or (no path, or blocked with no way around yet) stop where we are.
  if (path_.waypoints.size() >= 2 && !blocked_) {
    h.guidance = path_.waypoints;
  } else {
    h.guidance = {in.position};
  }
  const mapping::Clearance* map = in.map;
  h.distance = [map](const Eigen::Vector3d& p, Eigen::Vector3d* g) { return map->distance(p, g); };
  h.known_free = [map](const Eigen::Vector3d& p) { return map->knownFree(p); };
  h.peers = peers;
  const back_end::HorizonResult r = horizon_.replan(h);
  out.safe = r.safe;
  SharedTrajectory t;
  t.version = ++trajectory_version_;
  t.path_version = path_.version;
  t.stamp = in.time;
  committed_at_ = in.time;
  if (r.safe && in.following) {
    t.spline = horizon_.trajectory();
  } else {
    // Braking to a hover (the mission brakes to where it can stop at a_max): that is what peers should
    // expect of us until the mission follows a trajectory again.
    const double v = in.velocity.norm();
    const Eigen::Vector3d stop = in.position + in.velocity * (v / (2.0 * params_.a_max));
    t.spline = back_end::hoverSpline(stop, in.time, params_.knot_interval);
    t.emergency = true;
    if (!r.safe) out.log += (out.log.empty() ? "" : "; ") + std::string("back end: ") + r.detail;
  }
  out.trajectory = std::move(t);
  out.backend_ms = threadCpuMs() - c0;
  last_backend_ = {in.time, out.backend_ms, r};
}

PlanningOutput AgentPlanner::step(const PlanningInput& in) {
  if (in.map == nullptr || in.peers == nullptr || in.messages == nullptr) {
    throw std::invalid_argument("AgentPlanner::step needs the map, the peers and the messages");
  }
  PlanningOutput out;
  for (const PeerState& p : *in.peers) {
    const auto known = std::find(down_.begin(), down_.end(), p.id);
    if (!p.live && known == down_.end()) {
      down_.push_back(p.id);
      need_backend_ = true;  // it no longer flies the trajectory we planned against
      if (waiting_on_ == p.id) waiting_on_.reset();
      if (yielding_to_ == p.id) yielding_to_.reset();
      requests_.erase(std::remove(requests_.begin(), requests_.end(), p.id), requests_.end());
      out.log += "agent " + std::to_string(p.id) +
                 " is down (the world counts it out): keeping clear of its last position and where it can drift; ";
    } else if (p.live && known != down_.end()) {
      down_.erase(known);
    }
  }
  if (in.time - last_heartbeat_ >= kHeartbeatPeriod) {
    out.messages.push_back(message(PriorityKind::kHeartbeat, 0, in.time));
    last_heartbeat_ = in.time;
  }
  for (const PriorityMessage& m : *in.messages) {
    if (m.target != me_.id || m.kind != PriorityKind::kReplanRequest) continue;
    // Only a lower-priority peer may ask, and only about the path we still have (a request about an
    // older one was overtaken by our re-plan since).
    if (front_end::higherPriority(m.level, m.from, me_.priority, me_.id)) {
      out.log += "ignored a re-plan request from higher-priority agent " + std::to_string(m.from) + "; ";
      continue;
    }
    if (m.conflict_path_version != path_.version) continue;
    if (std::find(requests_.begin(), requests_.end(), m.from) == requests_.end()) requests_.push_back(m.from);
    fresh_request_ = true;
  }
  have_map_ = have_map_ || in.map_updated;
  if (!have_map_ || !in.active) return out;

  // Progress: the length of the path still ahead (a detour the path takes on purpose is progress; the
  // straight distance to the goal is not the measure), or the distance to the goal without a path.
  const double d = path2d_.size() >= 2 ? front_end::pathLength(front_end::aheadOf(path2d_, xy(in.position)))
                                       : (me_.goal - in.position).norm();
  if (d < best_distance_ - kProgressStep || !in.following) {
    best_distance_ = d;
    best_distance_time_ = in.time;
  }
  std::vector<front_end::PeerPath> peers;
  for (const PeerState& p : *in.peers) {
    // A peer the world counts out goes nowhere: its path binds no one (where it is, the lidar maps and the
    // back end keeps clear of).
    if (p.path.version == 0 || !p.live) continue;
    front_end::PeerPath pp;
    pp.id = p.id;
    pp.priority = p.priority;  // its latest announcement (path or heartbeat)
    pp.position = xy(p.stamp >= 0 ? p.position : p.path.waypoints.front());
    pp.version = p.path.version;
    front_end::Path2D whole;
    for (const Eigen::Vector3d& w : p.path.waypoints) whole.push_back(xy(w));
    pp.path = p.stamp >= 0 ? front_end::aheadOf(whole, pp.position) : whole;
    peers.push_back(std::move(pp));
  }
  if (in.map_updated && !blocked_) blocked_ = blockedAhead(*in.map, xy(in.position));
  const std::string trigger = frontEndTrigger(in, peers);
  if (!trigger.empty()) runFrontEnd(in, peers, trigger, out);
  if (in.plan_trajectory) {
    const std::vector<back_end::PeerTrajectory> near = peerTrajectories(in, out.log);
    // Checked only while following (braking, the next run starts over against every peer anyway).
    const std::string conflict =
        in.following && params_.optimizer.peer_check ? newPeerConflict(in, near, out.log) : std::string();
    if (!conflict.empty()) {
      out.log += (out.log.empty() ? "" : "; ") + conflict + ": re-planning now";
      need_backend_ = true;
    }
    if (need_backend_ || in.time >= next_backend_ - 1e-9) runBackEnd(in, near, out);
  }
  return out;
}

}  // namespace swarm::planning
