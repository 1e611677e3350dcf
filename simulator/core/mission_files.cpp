#include "simulator/core/mission_files.hpp"

#include <filesystem>
#include <stdexcept>

namespace swarm::sim {
namespace {

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

std::FILE* open(const std::string& path, bool append) {
  std::FILE* f = std::fopen(path.c_str(), append ? "a" : "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + path);
  return f;
}

}  // namespace

nlohmann::json worldJson(const Scenario& sc, const MissionRecorder& recorder) {
  nlohmann::json obstacles = nlohmann::json::array();
  for (const Obstacle& o : sc.obstacles) {
    nlohmann::json j = {{"center", vec(o.center)}, {"from_forest", o.from_forest}};
    if (o.shape == Obstacle::Shape::kBox) {
      j["type"] = "box";
      j["size"] = vec(o.size);
    } else {
      j["type"] = "cylinder";
      j["radius"] = o.radius;
      j["height"] = o.height;
    }
    obstacles.push_back(j);
  }
  nlohmann::json agents = nlohmann::json::array();
  for (const AgentSpec& a : sc.agents) {
    nlohmann::json shortest = nullptr;
    if (const auto& path = recorder.shortestPath(a.id)) {
      shortest = nlohmann::json::array();
      for (const Eigen::Vector2d& p : path->points) shortest.push_back({p.x(), p.y()});
    }
    agents.push_back({{"id", a.id},
                      {"priority", a.priority},
                      {"start", vec(a.start)},
                      {"goal", vec(a.goal)},
                      {"shortest_path", shortest}});
  }
  return {{"scenario", sc.name},
          {"seed", sc.seed},
          {"bounds", {{"min", vec(sc.bounds.min)}, {"max", vec(sc.bounds.max)}}},
          {"vehicle_radius_m", sc.vehicle.radius},
          {"goal_tolerance_m", sc.mission.goal_tolerance_m},
          {"obstacles", obstacles},
          {"agents", agents}};
}

MissionFiles::MissionFiles(const std::string& out_dir, const ResumePoint* resume) : dir_(out_dir) {
  std::filesystem::create_directories(out_dir);
  std::filesystem::remove(startFailurePath(out_dir));  // a previous run's, not this one's
  const std::string gt_path = groundTruthPath(out_dir);
  // A tick the killed world did not finish is cut off before the log goes on.
  if (resume != nullptr) std::filesystem::resize_file(gt_path, resume->log.complete_bytes);
  ground_truth_ = open(gt_path, resume != nullptr);
  if (resume == nullptr) writeGroundTruthHeader(ground_truth_);
  events_ = open(eventsPath(out_dir), resume != nullptr);
}

void MissionFiles::writeWorld(const Scenario& sc, const MissionRecorder& recorder) {
  writeJson(dir_ + "/world.json", worldJson(sc, recorder));
}

MissionFiles::~MissionFiles() {
  if (ground_truth_ != nullptr) std::fclose(ground_truth_);
  if (events_ != nullptr) std::fclose(events_);
}

void MissionFiles::tickRecorded(double t, const std::vector<VehicleState>& states) {
  for (const VehicleState& s : states) writeGroundTruthRow(ground_truth_, t, s);
  // On disk before this tick's clock goes out: a world started with --resume continues from the last tick in
  // the log, which is then never behind what the agents have seen.
  std::fflush(ground_truth_);
}

void MissionFiles::event(const nlohmann::json& j) {
  std::fprintf(events_, "%s\n", j.dump().c_str());
  std::fflush(events_);
}

}  // namespace swarm::sim
