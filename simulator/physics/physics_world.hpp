#pragma once
// The ODE world: static obstacles and a ground plane from the scenario, one rigid body per quadrotor with a
// rotor model (thrust k_f w^2, yaw torque k_m w^2, first-order motor lag, saturation), linear and angular
// drag, gravity; contacts between vehicles and everything else, reported once per contact episode.
// No DDS, no clock: the caller steps it.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <memory>
#include <tuple>
#include <vector>

#include "common/types/vehicle_mode.hpp"
#include "common/config/vehicle_params.hpp"
#include "common/scenario/scenario.hpp"

struct dxWorld;
struct dxSpace;
struct dxGeom;
struct dxBody;
struct dxJointGroup;

namespace swarm::sim {


struct VehicleState {
  std::uint32_t id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();         // world [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();         // world [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();     // world, kinematic [m/s^2]
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero(); // body [rad/s]
  std::array<double, 4> rotor_speed{};                        // actual [rad/s]
  VehicleMode mode = VehicleMode::kLanded;
};

struct ContactEpisode {
  enum class Kind { kObstacle, kGround, kVehicle };
  Kind kind = Kind::kObstacle;
  std::uint32_t vehicle = 0;
  std::uint32_t other_vehicle = 0;    // kVehicle: the other id (> vehicle)
  std::size_t obstacle_index = 0;     // kObstacle: index in Scenario::obstacles
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double relative_speed = 0.0;        // [m/s]
};

class PhysicsWorld {
 public:
  // Vehicles start landed at their take-off points (below each agent's start, resting on the ground).
  explicit PhysicsWorld(const Scenario& scenario);
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  std::size_t vehicleCount() const { return vehicles_.size(); }
  // Index of the vehicle with agent id `id`, or -1.
  int indexOf(std::uint32_t id) const;

  // Commanded rotor speeds [rad/s], clamped to [0, rotor_speed_max]; the motors follow with their lag.
  void setRotorCommand(std::size_t index, const std::array<double, 4>& command);
  // Puts the vehicle in a mode (crashed and landed vehicles get their rotors stopped).
  void setMode(std::size_t index, VehicleMode mode);
  // Places a vehicle at p with `velocity`, no rotation rate, rotors already turning at `rotor_speed` (tests;
  // a resumed mission).
  void teleport(std::size_t index, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                const Eigen::Vector3d& velocity, double rotor_speed);

  // One physics step of dt seconds: motors, forces, contacts, integration. Returns the contact episodes that
  // started in this step (a pair counts again only after it was apart for `episode_gap` seconds).
  std::vector<ContactEpisode> step(double dt);

  VehicleState state(std::size_t index) const;
  // True if the vehicle touches the ground now.
  bool onGround(std::size_t index) const { return vehicles_[index].ground_contact; }
  double time() const { return time_; }
  const Scenario& scenario() const { return scenario_; }

  // ODE handles for the lidar (which casts rays against the same space).
  dxSpace* space() const { return space_; }
  dxGeom* vehicleGeom(std::size_t index) const { return vehicles_[index].geom; }

  static constexpr double kEpisodeGap = 0.1;  // [s] apart before a new contact episode counts

 private:
  struct Vehicle {
    std::uint32_t id = 0;
    dxBody* body = nullptr;
    dxGeom* geom = nullptr;
    std::array<double, 4> rotor{};
    std::array<double, 4> command{};
    Eigen::Vector3d last_velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
    VehicleMode mode = VehicleMode::kLanded;
    bool ground_contact = false;
  };
  struct Touch {  // a pair in contact during the current step
    std::size_t vehicle;
    int kind;          // ContactEpisode::Kind
    std::size_t other; // obstacle index or vehicle index
    Eigen::Vector3d position;
    double relative_speed;  // before the contact's impulse [m/s]
  };

  static void nearCallback(void* data, dxGeom* a, dxGeom* b);
  void collide(dxGeom* a, dxGeom* b);

  const Scenario& scenario_;
  config::VehicleParams params_;
  dxWorld* world_ = nullptr;
  dxSpace* space_ = nullptr;
  dxJointGroup* contacts_ = nullptr;
  dxGeom* ground_ = nullptr;
  std::vector<dxGeom*> obstacle_geoms_;
  std::vector<Vehicle> vehicles_;
  std::vector<Touch> touches_;
  // Last time each (vehicle, kind, other) pair touched, to tell episodes apart.
  std::vector<std::tuple<std::size_t, int, std::size_t, double>> last_touch_;
  double time_ = 0.0;
};

}  // namespace swarm::sim
