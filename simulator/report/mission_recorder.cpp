#include "simulator/report/mission_recorder.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace swarm::sim {
namespace {

nlohmann::json finiteOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json timingJson(const TimingStats& s) {
  return {{"count", s.count()},
          {"median", s.quantileMs(0.5)},
          {"p99", s.quantileMs(0.99)},
          {"max", s.maxMs()},
          {"mean", s.meanMs()},
          {"total", s.totalMs()}};
}

}  // namespace

MissionRecorder::MissionRecorder(const Scenario& scenario) : scenario_(scenario) {
  for (const AgentSpec& a : scenario.agents) {
    Track t;
    t.id = a.id;
    t.goal = a.goal;
    t.shortest = shortestPath2D(scenario.obstacles, scenario.bounds,
                                queryFor(scenario, a, scenario.mission.reference_clearance_m));
    tracks_.push_back(t);
  }
}

void MissionRecorder::record(double t, const std::vector<VehicleState>& states) {
  const double r = scenario_.vehicle.radius;
  const double tolerance = scenario_.mission.goal_tolerance_m;
  for (std::size_t i = 0; i < states.size() && i < tracks_.size(); ++i) {
    const VehicleState& s = states[i];
    Track& k = tracks_[i];
    k.last_mode = s.mode;
    if (s.mode == VehicleMode::kCrashed) k.crashed = true;
    const bool airborne = s.position.z() > scenario_.bounds.min.z() + r + 0.02;
    if (!k.takeoff_time && airborne) k.takeoff_time = t;
    if (!k.goal_time) {
      if (k.has_last) k.path_length += (s.position - k.last).norm();
      k.max_speed = std::max(k.max_speed, s.velocity.norm());
      if (!k.crashed && (s.position - k.goal).norm() <= tolerance) k.goal_time = t;
    }
    if (airborne && !scenario_.obstacles.empty()) {
      k.min_clearance = std::min(k.min_clearance, scenario_.obstacleDistance(s.position) - r);
    }
    k.last = s.position;
    k.has_last = true;
  }
  for (std::size_t i = 0; i < states.size(); ++i) {
    for (std::size_t j = i + 1; j < states.size(); ++j) {
      min_separation_ = std::min(min_separation_, (states[i].position - states[j].position).norm());
    }
  }
}

void MissionRecorder::collision(const ContactEpisode& e) {
  if (e.kind == ContactEpisode::Kind::kVehicle) {
    ++inter_agent_collisions_;
  } else {
    ++obstacle_collisions_;
  }
  for (Track& k : tracks_) {
    if (k.id == e.vehicle || (e.kind == ContactEpisode::Kind::kVehicle && k.id == e.other_vehicle)) ++k.collisions;
  }
}

void MissionRecorder::rejectedCommand(std::uint32_t agent_id, const std::string& reason) {
  ++rejected_reasons_[reason];
  for (Track& k : tracks_) {
    if (k.id == agent_id) {
      ++k.rejected;
      return;
    }
  }
  ++rejected_unknown_;
}

void MissionRecorder::planning(std::uint32_t agent_id, const AgentPlanning& cumulative) {
  planning_[agent_id] = cumulative;
}

void MissionRecorder::agentDrops(std::uint32_t agent_id, const Drops& drops) { agent_drops_[agent_id] = drops; }

bool MissionRecorder::reached(std::uint32_t agent_id) const {
  for (const Track& k : tracks_) {
    if (k.id == agent_id) return k.goal_time.has_value();
  }
  return false;
}

const std::optional<ShortestPath>& MissionRecorder::shortestPath(std::uint32_t agent_id) const {
  static const std::optional<ShortestPath> kNone;
  for (const Track& k : tracks_) {
    if (k.id == agent_id) return k.shortest;
  }
  return kNone;
}

std::uint64_t MissionRecorder::rejectedTotal() const {
  std::uint64_t n = rejected_unknown_;
  for (const Track& k : tracks_) n += k.rejected;
  return n;
}

bool MissionRecorder::success() const {
  if (obstacle_collisions_ != 0 || inter_agent_collisions_ != 0) return false;
  for (const Track& k : tracks_) {
    if (!k.goal_time) return false;
  }
  return true;
}

nlohmann::json MissionRecorder::report(const Context& c) const {
  nlohmann::json agents = nlohmann::json::array();
  TimingStats mapping, frontend, backend;
  double spl_sum = 0.0;
  bool spl_defined = !tracks_.empty();
  for (const Track& k : tracks_) {
    nlohmann::json a;
    a["id"] = k.id;
    a["reached_goal"] = k.goal_time.has_value();
    a["time_to_goal_s"] = k.goal_time ? nlohmann::json(*k.goal_time) : nlohmann::json(nullptr);
    a["path_length_m"] = k.path_length;
    const double flight = k.goal_time && k.takeoff_time ? *k.goal_time - *k.takeoff_time : 0.0;
    a["mean_speed_mps"] = flight > 0 ? nlohmann::json(k.path_length / flight) : nlohmann::json(nullptr);
    a["max_speed_mps"] = k.max_speed;
    a["min_obstacle_clearance_m"] = finiteOrNull(k.min_clearance);
    a["shortest_path_m"] = k.shortest ? nlohmann::json(k.shortest->length) : nlohmann::json(nullptr);
    a["path_efficiency"] = k.shortest && k.goal_time && k.path_length > 0
                               ? nlohmann::json(k.shortest->length / k.path_length)
                               : nlohmann::json(nullptr);
    if (k.shortest) {
      const bool succeeded = k.goal_time.has_value() && k.collisions == 0;
      spl_sum += succeeded ? k.shortest->length / std::max(k.path_length, k.shortest->length) : 0.0;
    } else {
      spl_defined = false;
    }
    a["takeoff_time_s"] = k.takeoff_time ? nlohmann::json(*k.takeoff_time) : nlohmann::json(nullptr);
    a["collisions"] = k.collisions;
    a["final_state"] = vehicleModeName(k.last_mode);
    a["rejected_commands"] = k.rejected;
    if (auto it = agent_drops_.find(k.id); it != agent_drops_.end()) {
      a["agent_rejected_samples"] = it->second.rejected;
      a["agent_overflowed_samples"] = it->second.overflowed;
      a["agent_refused_writes"] = it->second.refused_writes;
      a["agent_reconnects"] = it->second.reconnects;
    }
    if (auto it = planning_.find(k.id); it != planning_.end()) {
      a["planning"] = {{"mapping_ms", timingJson(it->second.mapping)},
                       {"frontend_ms", timingJson(it->second.frontend)},
                       {"backend_ms", timingJson(it->second.backend)}};
      mapping.merge(it->second.mapping);
      frontend.merge(it->second.frontend);
      backend.merge(it->second.backend);
    }
    agents.push_back(a);
  }
  nlohmann::json j;
  j["scenario"] = scenario_.name;
  j["success"] = success();
  j["clock"] = c.clock;
  j["secure"] = c.secure;
  j["sim_time_s"] = c.sim_time_s;
  j["wall_time_s"] = c.wall_time_s;
  j["run_wall_time_s"] = c.run_wall_time_s;
  const double run_sim = c.sim_time_s - c.start_sim_s;
  j["realtime_factor"] = c.run_wall_time_s > 0 ? nlohmann::json(run_sim / c.run_wall_time_s) : nlohmann::json(nullptr);
  j["sim_time_slipped_s"] = c.sim_time_slipped_s ? nlohmann::json(*c.sim_time_slipped_s) : nlohmann::json(nullptr);
  j["max_tick_lateness_ms"] =
      c.max_tick_lateness_ms ? nlohmann::json(*c.max_tick_lateness_ms) : nlohmann::json(nullptr);
  j["collisions"] = {{"obstacle", obstacle_collisions_}, {"inter_agent", inter_agent_collisions_}};
  j["min_separation_m"] = finiteOrNull(min_separation_);
  j["spl"] = spl_defined ? nlohmann::json(spl_sum / static_cast<double>(tracks_.size())) : nlohmann::json(nullptr);
  j["reference_clearance_m"] = scenario_.mission.reference_clearance_m;
  j["agents"] = agents;
  j["planning"] = {{"mapping_ms", timingJson(mapping)}, {"frontend_ms", timingJson(frontend)},
                   {"backend_ms", timingJson(backend)}};
  j["end_reason"] = c.end_reason;
  j["timed_out"] = c.timed_out;
  j["seed"] = scenario_.seed;
  j["inputs"] = {{"scenario_file", c.scenario_file}, {"qos_file", c.qos_file}};
  j["lost_agents"] = c.lost_agents;
  j["restarted_agents"] = c.restarted_agents;
  j["rejected_commands"] = {{"total", rejectedTotal()}, {"unknown_agent", rejected_unknown_},
                            {"by_reason", rejected_reasons_}};
  j["world_drops"] = {{"overflowed_samples", world_drops_.overflowed}, {"refused_writes", world_drops_.refused_writes}};
  if (tick_world_ms_.count() > 0) {
    j["lockstep_tick_wall_ms"] = {{"world", timingJson(tick_world_ms_)},
                                  {"answers_scan_ticks", timingJson(tick_answers_scan_ms_)},
                                  {"answers_other_ticks", timingJson(tick_answers_other_ms_)}};
  }
  return j;
}

void writeJson(const std::string& path, const nlohmann::json& j) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error("write error on " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + tmp + " to " + path);
}

}  // namespace swarm::sim
