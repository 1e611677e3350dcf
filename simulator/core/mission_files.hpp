#pragma once
// The files a mission leaves in its output folder, written as the world core records them (a WorldObserver):
//   world.json         the world as flown (the forest generated, the shortest paths), for plots and tools
//   ground_truth.csv   every vehicle at every tick (ground_truth_log.hpp), flushed each tick
//   events.jsonl       the report's events, one per line as they happen (a resumed world reads both back)
// report.json is written at the end (writeJson); start_failure.json instead when the mission never started
// (which agents did not join, and how far discovery got with each).

#include <cstdio>
#include <string>

#include "simulator/core/world_core.hpp"

namespace swarm::sim {

class MissionFiles : public WorldObserver {
 public:
  // Starts the two logs. With `resume`, the logs are continued: the ground-truth log is first cut back to its
  // last complete tick. Throws std::runtime_error naming a file it cannot write.
  explicit MissionFiles(const std::string& out_dir, const ResumePoint* resume = nullptr);
  ~MissionFiles() override;
  MissionFiles(const MissionFiles&) = delete;
  MissionFiles& operator=(const MissionFiles&) = delete;

  // world.json, from the recorder's shortest paths.
  void writeWorld(const Scenario& scenario, const MissionRecorder& recorder);
  void tickRecorded(double t, const std::vector<VehicleState>& states) override;
  void event(const nlohmann::json& event) override;

  const std::string& dir() const { return dir_; }
  static std::string groundTruthPath(const std::string& out_dir) { return out_dir + "/ground_truth.csv"; }
  static std::string eventsPath(const std::string& out_dir) { return out_dir + "/events.jsonl"; }
  static std::string startFailurePath(const std::string& out_dir) { return out_dir + "/start_failure.json"; }

 private:
  std::string dir_;
  std::FILE* ground_truth_ = nullptr;
  std::FILE* events_ = nullptr;
};

// The world as flown (world.json).
nlohmann::json worldJson(const Scenario& scenario, const MissionRecorder& recorder);

}  // namespace swarm::sim
