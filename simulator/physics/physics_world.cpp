#include "simulator/physics/physics_world.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "common/math/rotor_layout.hpp"

namespace swarm::sim {
namespace {

// What a geom is, stored in its user data: kind in the low 2 bits, index above.
enum GeomKind : std::uintptr_t { kGroundGeom = 0, kObstacleGeom = 1, kVehicleGeom = 2 };

void* tag(GeomKind kind, std::size_t index) {
  return reinterpret_cast<void*>((static_cast<std::uintptr_t>(index) << 2) | kind);
}
GeomKind kindOf(dGeomID g) { return static_cast<GeomKind>(reinterpret_cast<std::uintptr_t>(dGeomGetData(g)) & 3u); }
std::size_t geomIndex(dGeomID g) { return reinterpret_cast<std::uintptr_t>(dGeomGetData(g)) >> 2; }

void initOdeOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!dInitODE2(0)) throw std::runtime_error("ODE could not be initialised");
  });
}

}  // namespace

PhysicsWorld::PhysicsWorld(const Scenario& scenario) : scenario_(scenario), params_(scenario.vehicle) {
  initOdeOnce();
  world_ = dWorldCreate();
  dWorldSetGravity(world_, 0, 0, -params_.gravity);
  dWorldSetAutoDisableFlag(world_, 0);
  dWorldSetContactSurfaceLayer(world_, 0.001);
  space_ = dHashSpaceCreate(nullptr);
  contacts_ = dJointGroupCreate(0);

  ground_ = dCreatePlane(space_, 0, 0, 1, scenario.bounds.min.z());
  dGeomSetData(ground_, tag(kGroundGeom, 0));

  for (std::size_t i = 0; i < scenario.obstacles.size(); ++i) {
    const Obstacle& o = scenario.obstacles[i];
    dGeomID g = o.shape == Obstacle::Shape::kBox ? dCreateBox(space_, o.size.x(), o.size.y(), o.size.z())
                                                 : dCreateCylinder(space_, o.radius, o.height);  // axis: local z
    dGeomSetPosition(g, o.center.x(), o.center.y(), o.center.z());
    dGeomSetData(g, tag(kObstacleGeom, i));
    obstacle_geoms_.push_back(g);
  }

  for (std::size_t i = 0; i < scenario.agents.size(); ++i) {
    Vehicle v;
    v.id = scenario.agents[i].id;
    v.body = dBodyCreate(world_);
    dMass m;
    dMassSetZero(&m);
    dMassSetParameters(&m, params_.mass, 0, 0, 0, params_.inertia_xx, params_.inertia_yy, params_.inertia_zz, 0, 0,
                       0);
    dBodySetMass(v.body, &m);
    const Eigen::Vector3d& s = scenario.agents[i].start;
    dBodySetPosition(v.body, s.x(), s.y(), scenario.bounds.min.z() + params_.radius);
    v.geom = dCreateSphere(space_, params_.radius);
    dGeomSetBody(v.geom, v.body);
    dGeomSetData(v.geom, tag(kVehicleGeom, i));
    vehicles_.push_back(v);
  }
}

PhysicsWorld::~PhysicsWorld() {
  dJointGroupDestroy(contacts_);
  dSpaceDestroy(space_);  // destroys the geoms it holds
  dWorldDestroy(world_);
}

int PhysicsWorld::indexOf(std::uint32_t id) const {
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    if (vehicles_[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

void PhysicsWorld::setRotorCommand(std::size_t index, const std::array<double, 4>& command) {
  for (int r = 0; r < 4; ++r) vehicles_[index].command[r] = std::clamp(command[r], 0.0, params_.rotor_speed_max);
}

void PhysicsWorld::setMode(std::size_t index, VehicleMode mode) {
  Vehicle& v = vehicles_[index];
  v.mode = mode;
  if (mode == VehicleMode::kCrashed || mode == VehicleMode::kLanded) v.command = {0, 0, 0, 0};
}

void PhysicsWorld::teleport(std::size_t index, const Eigen::Vector3d& p, const Eigen::Quaterniond& q,
                            const Eigen::Vector3d& velocity, double rotor_speed) {
  Vehicle& v = vehicles_[index];
  dBodySetPosition(v.body, p.x(), p.y(), p.z());
  const dQuaternion dq = {q.w(), q.x(), q.y(), q.z()};
  dBodySetQuaternion(v.body, dq);
  dBodySetLinearVel(v.body, velocity.x(), velocity.y(), velocity.z());
  dBodySetAngularVel(v.body, 0, 0, 0);
  v.last_velocity = velocity;
  v.rotor = {rotor_speed, rotor_speed, rotor_speed, rotor_speed};
  v.command = v.rotor;
}

void PhysicsWorld::nearCallback(void* data, dGeomID a, dGeomID b) { static_cast<PhysicsWorld*>(data)->collide(a, b); }

void PhysicsWorld::collide(dGeomID a, dGeomID b) {
  if (kindOf(a) != kVehicleGeom && kindOf(b) != kVehicleGeom) return;  // static against static
  if (kindOf(a) != kVehicleGeom) std::swap(a, b);
  constexpr int kMaxContacts = 4;
  dContact contact[kMaxContacts];
  const int n = dCollide(a, b, kMaxContacts, &contact[0].geom, sizeof(dContact));
  if (n <= 0) return;
  const std::size_t va = geomIndex(a);
  for (int i = 0; i < n; ++i) {
    contact[i].surface.mode = dContactBounce | dContactApprox1;
    contact[i].surface.mu = 0.8;
    contact[i].surface.bounce = 0.1;
    contact[i].surface.bounce_vel = 0.1;
    dJointID j = dJointCreateContact(world_, contacts_, &contact[i]);
    dJointAttach(j, dGeomGetBody(a), dGeomGetBody(b));
  }
  const Eigen::Vector3d where(contact[0].geom.pos[0], contact[0].geom.pos[1], contact[0].geom.pos[2]);
  auto velocity = [](dGeomID g) {
    dBodyID body = dGeomGetBody(g);
    if (body == nullptr) return Eigen::Vector3d(Eigen::Vector3d::Zero());
    const dReal* v = dBodyGetLinearVel(body);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  };
  const double relative = (velocity(a) - velocity(b)).norm();
  switch (kindOf(b)) {
    case kGroundGeom:
      vehicles_[va].ground_contact = true;
      touches_.push_back({va, static_cast<int>(ContactEpisode::Kind::kGround), 0, where, relative});
      break;
    case kObstacleGeom:
      touches_.push_back({va, static_cast<int>(ContactEpisode::Kind::kObstacle), geomIndex(b), where, relative});
      break;
    case kVehicleGeom: {
      const std::size_t vb = geomIndex(b);
      touches_.push_back(
          {std::min(va, vb), static_cast<int>(ContactEpisode::Kind::kVehicle), std::max(va, vb), where, relative});
      break;
    }
  }
}

std::vector<ContactEpisode> PhysicsWorld::step(double dt) {
  const Eigen::Matrix4d allocation = allocationMatrix(params_);
  const double lag = 1.0 - std::exp(-dt / params_.motor_time_constant);
  for (Vehicle& v : vehicles_) {
    Eigen::Vector4d w2;
    for (int r = 0; r < 4; ++r) {
      const double target = v.mode == VehicleMode::kCrashed ? 0.0 : v.command[r];
      v.rotor[r] = std::clamp(v.rotor[r] + (target - v.rotor[r]) * lag, 0.0, params_.rotor_speed_max);
      w2[r] = v.rotor[r] * v.rotor[r];
    }
    const Eigen::Vector4d wrench = allocation * w2;  // thrust, torque x, y, z (body)
    dBodyAddRelForce(v.body, 0, 0, wrench[0]);
    dBodyAddRelTorque(v.body, wrench[1], wrench[2], wrench[3]);
    const dReal* vel = dBodyGetLinearVel(v.body);
    dBodyAddForce(v.body, -params_.linear_drag * vel[0], -params_.linear_drag * vel[1],
                  -params_.linear_drag * vel[2]);
    const dReal* omega = dBodyGetAngularVel(v.body);  // world frame; drag is isotropic, so frames do not matter
    dBodyAddTorque(v.body, -params_.angular_drag * omega[0], -params_.angular_drag * omega[1],
                   -params_.angular_drag * omega[2]);
    v.ground_contact = false;
  }

  touches_.clear();
  dSpaceCollide(space_, this, &PhysicsWorld::nearCallback);
  dWorldStep(world_, dt);
  dJointGroupEmpty(contacts_);
  time_ += dt;

  for (Vehicle& v : vehicles_) {
    const dReal* vel = dBodyGetLinearVel(v.body);
    const Eigen::Vector3d now(vel[0], vel[1], vel[2]);
    v.acceleration = (now - v.last_velocity) / dt;
    v.last_velocity = now;
  }

  std::vector<ContactEpisode> started;
  for (const Touch& t : touches_) {
    auto it = std::find_if(last_touch_.begin(), last_touch_.end(), [&](const auto& e) {
      return std::get<0>(e) == t.vehicle && std::get<1>(e) == t.kind && std::get<2>(e) == t.other;
    });
    const bool fresh = it == last_touch_.end() || time_ - std::get<3>(*it) > kEpisodeGap + 0.5 * dt;
    if (it == last_touch_.end()) {
      last_touch_.emplace_back(t.vehicle, t.kind, t.other, time_);
    } else {
      std::get<3>(*it) = time_;
    }
    if (!fresh) continue;
    ContactEpisode e;
    e.kind = static_cast<ContactEpisode::Kind>(t.kind);
    e.vehicle = vehicles_[t.vehicle].id;
    e.position = t.position;
    e.relative_speed = t.relative_speed;
    if (e.kind == ContactEpisode::Kind::kVehicle) {
      e.other_vehicle = vehicles_[t.other].id;
    } else {
      e.obstacle_index = t.other;
    }
    started.push_back(e);
  }
  return started;
}

VehicleState PhysicsWorld::state(std::size_t index) const {
  const Vehicle& v = vehicles_[index];
  VehicleState s;
  s.id = v.id;
  const dReal* p = dBodyGetPosition(v.body);
  const dReal* q = dBodyGetQuaternion(v.body);  // w, x, y, z
  const dReal* w = dBodyGetAngularVel(v.body);  // world frame
  s.position = Eigen::Vector3d(p[0], p[1], p[2]);
  s.velocity = v.last_velocity;
  s.acceleration = v.acceleration;
  s.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  s.angular_velocity = s.orientation.conjugate() * Eigen::Vector3d(w[0], w[1], w[2]);
  s.rotor_speed = v.rotor;
  s.mode = v.mode;
  return s;
}

}  // namespace swarm::sim
