#pragma once
// swarm-view's picture of the swarm, without DDS: what the world description, the ground truth and the agents'
// shared plans say, turned into the messages of the bridge's channels (Foxglove's well-known schemas as JSON:
// foxglove.SceneUpdate, foxglove.FrameTransforms, foxglove.PointCloud, foxglove.Log; and the status panel's
// summary). The DDS side (view_link.hpp) feeds it samples as they arrive; tests feed it made-up ones.
//
// Every sample is checked before it is used (finite numbers, an agent id of the world description, sane sizes):
// a sample that fails is dropped and counted (rejected()), never drawn.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "idl/agent.h"
#include "idl/world.h"

namespace swarm::view {

// Foxglove's time: {"sec", "nsec"} from sim seconds (negative and non-finite times become 0).
nlohmann::json foxgloveTime(double seconds);
// Sim seconds as the protocol's nanosecond timestamp.
std::uint64_t nanoseconds(double seconds);

struct SceneLimits {
  std::size_t trail_points = 200;     // newest positions kept per vehicle (50 m of flight)
  double trail_spacing = 0.25;        // a new trail point once the vehicle moved this far [m]
  double trajectory_step = 0.1;       // the planned trajectory is drawn at this spacing in time [s]
  std::size_t scan_points = 1500;     // a scan is decimated to at most this many points for the page
};

class SceneModel {
 public:
  explicit SceneModel(SceneLimits limits = {}) : limits_(limits) {}

  // Inputs. Each returns false (and counts the sample as rejected) when the sample fails its checks.
  bool world(const WorldDescription& w);
  bool groundTruth(const GroundTruth& g);
  // Every vehicle of a swarm/fleet sample; the ids it took (each vehicle that failed its checks is rejected).
  std::vector<std::uint32_t> fleet(const FleetTruth& f);
  bool path(const Path& p);
  bool trajectory(const Trajectory& t);
  bool status(const Status& s);
  // `wall_s`: when it arrived (steady seconds), for the measured real-time factor.
  bool clock(const Clock& c, double wall_s);
  bool collision(const CollisionEvent& c);

  bool hasWorld() const { return world_.has_value(); }
  double simTime() const { return sim_time_; }
  std::uint64_t rejected() const { return rejected_; }
  // Agent ids in the world description's order.
  std::vector<std::uint32_t> agentIds() const;

  // foxglove.SceneUpdate of what does not move: the bounds, the obstacles, every goal with its label.
  nlohmann::json worldScene() const;
  // foxglove.SceneUpdate of the vehicles (spheres of d_uav/2, labelled, red in a pair closer than d_uav or when
  // crashed), the pairs closer than d_uav (red lines) and the collisions so far.
  nlohmann::json vehicleScene() const;
  // foxglove.SceneUpdate of every vehicle's trail, guidance path and planned trajectory.
  nlohmann::json planScene() const;
  // foxglove.FrameTransforms: "world" -> "agent_K" for each of `ids` at its newest ground truth.
  nlohmann::json transforms(const std::vector<std::uint32_t>& ids) const;
  nlohmann::json transform(std::uint32_t id) const { return transforms({id}); }
  // The status panel (skyswarm.ViewSummary): sim time, real-time factor, each agent's state and whether it is at
  // its goal, the pairs closer than d_uav, the minimum separation so far.
  nlohmann::json summary() const;
  // foxglove.Log entries for what happened since the last call: collisions, vehicle and agent state changes,
  // the mission's phase.
  std::vector<nlohmann::json> takeLogs();
  // foxglove.PointCloud of a scan's returns, decimated to limits.scan_points; nullopt when the scan fails its
  // checks.
  std::optional<nlohmann::json> pointCloud(const LidarScan& s) const;

 private:
  struct Vehicle {
    std::uint32_t id = 0;
    Eigen::Vector3d goal = Eigen::Vector3d::Zero();
    bool seen = false;
    double stamp = 0.0;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
    VehicleState state = VEHICLE_LANDED;
    std::deque<Eigen::Vector3d> trail;
    std::vector<Eigen::Vector3d> path;
    std::vector<Eigen::Vector3d> trajectory;  // sampled
    std::optional<AgentState> agent_state;
    bool at_goal = false;
    double distance_to_goal = 0.0;
    std::string detail;
  };
  struct ClosePair {
    std::uint32_t a = 0, b = 0;
    double distance = 0.0;
  };
  Vehicle* find(std::uint32_t id);
  bool reject();
  void log(int level, const std::string& name, const std::string& message);
  std::vector<ClosePair> closePairs() const;
  bool takeGroundTruth(const GroundTruth& g);  // groundTruth() without the separation update
  void updateSeparation();

  SceneLimits limits_;
  std::optional<WorldDescription> world_;
  std::vector<Vehicle> vehicles_;  // in the world description's order
  double sim_time_ = 0.0;
  std::optional<MissionPhase> phase_;
  double realtime_factor_ = 0.0;
  std::deque<std::pair<double, double>> clock_history_;  // (wall, sim) of recent clocks
  double min_separation_ = -1.0;  // < 0: no two flying vehicles seen yet
  std::uint32_t min_pair_a_ = 0, min_pair_b_ = 0;
  std::vector<CollisionEvent> collisions_;
  std::vector<nlohmann::json> logs_;
  std::uint64_t rejected_ = 0;
};

}  // namespace swarm::view
