// Configuration structs: defaults are valid, every numeric field refuses NaN and out-of-range values naming
// itself, and the cross-field rules hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/config/fields.hpp"
#include "common/config/planner_params.hpp"
#include "common/config/vehicle_params.hpp"
#include "common/config/world_params.hpp"

namespace swarm::config {
namespace {

// Sets the numeric field number `target` (in visiting order) to `value`; counts fields.
class Poker {
 public:
  Poker(int target, double value) : target_(target), value_(value) {}
  void number(const char* name, double& v, const char*, double, double) {
    if (index_++ == target_) {
      v = value_;
      hit_ = name;
    }
  }
  void integer(const char* name, int& v, const char*, int, int) {
    if (index_++ == target_) {
      v = (std::isfinite(value_) && std::abs(value_) < 1e9) ? static_cast<int>(value_)
                                                            : (value_ > 0 ? 1000000000 : -1000000000);
      hit_ = name;
    }
  }
  void flag(const char*, bool&) {}
  void choice(const char*, std::string&, std::initializer_list<const char*>) {}
  template <class Sub>
  void section(const char* name, Sub& sub) {
    const int before = index_;
    Sub::fields(sub, *this);
    if (target_ >= before && target_ < index_) hit_ = std::string(name) + "." + hit_;
  }
  int count() const { return index_; }
  const std::string& hit() const { return hit_; }

 private:
  int target_;
  double value_;
  int index_ = 0;
  std::string hit_;
};

template <class Params>
void expectEveryFieldRefuses(const std::string& section, double bad) {
  Params probe;
  Poker counter(-1, 0.0);
  Params::fields(probe, counter);
  ASSERT_GT(counter.count(), 0);
  for (int i = 0; i < counter.count(); ++i) {
    Params p;
    Poker poke(i, bad);
    Params::fields(p, poke);
    try {
      p.validate();
      ADD_FAILURE() << section << "." << poke.hit() << " = " << bad << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), section + "." + poke.hit()) << e.what();
    }
  }
}

TEST(Config, DefaultsAreValid) {
  EXPECT_NO_THROW(VehicleParams().validate());
  EXPECT_NO_THROW(WorldParams().validate());
  EXPECT_NO_THROW(MissionParams().validate());
  EXPECT_NO_THROW(PlannerParams().validate());
}

TEST(Config, EveryNumericFieldRefusesNaN) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expectEveryFieldRefuses<VehicleParams>("vehicle", nan);
  expectEveryFieldRefuses<WorldParams>("world", nan);
  expectEveryFieldRefuses<MissionParams>("mission", nan);
  expectEveryFieldRefuses<PlannerParams>("planner", nan);
}

TEST(Config, EveryNumericFieldRefusesInfinityAndHugeNegatives) {
  for (double bad : {std::numeric_limits<double>::infinity(), -1e12}) {
    expectEveryFieldRefuses<VehicleParams>("vehicle", bad);
    expectEveryFieldRefuses<WorldParams>("world", bad);
    expectEveryFieldRefuses<MissionParams>("mission", bad);
    expectEveryFieldRefuses<PlannerParams>("planner", bad);
  }
}

TEST(Config, ChoicesAreChecked) {
  PlannerParams p;
  p.front_end = "astar";
  EXPECT_THROW(p.validate(), ConfigError);
  p.front_end = "plain";
  p.back_end = "usenko";
  EXPECT_NO_THROW(p.validate());
}

TEST(Config, CrossFieldRules) {
  WorldParams w;
  w.physics_rate_hz = 450;  // not a multiple of 100 Hz
  EXPECT_THROW(w.validate(), ConfigError);
  w = WorldParams();
  w.lidar.azimuth_step_deg = 0.7;  // does not divide 360
  EXPECT_THROW(w.validate(), ConfigError);
  w = WorldParams();
  w.lidar.range_min = 40;  // above range_max
  EXPECT_THROW(w.validate(), ConfigError);
  w = WorldParams();
  w.lidar.rate_hz = 30;  // 100 Hz is no multiple of it
  EXPECT_THROW(w.validate(), ConfigError);
  w = WorldParams();
  w.lidar.channels = 32;
  w.lidar.azimuth_step_deg = 0.3515625;  // 1024 per turn: 32768 rays, the most a scan sample carries
  EXPECT_NO_THROW(w.validate());
  w.lidar.azimuth_step_deg = 0.3;  // 1200 per turn: 38400 rays
  try {
    w.validate();
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "world.lidar.azimuth_step_deg");
    EXPECT_NE(std::string(e.what()).find("38400 rays"), std::string::npos) << e.what();
  }

  VehicleParams v;
  v.rotor_speed_max = 700;  // barely above hover: thrust-to-weight < 1.5
  EXPECT_THROW(v.validate(), ConfigError);
  v = VehicleParams();
  v.radius = 0.1;  // smaller than the arm
  EXPECT_THROW(v.validate(), ConfigError);

  PlannerParams p;
  p.mapping.esdf_size_xy = 40;  // the distance field's box would not fit in the rolling buffer
  try {
    p.validate();
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "planner.mapping.esdf_size_xy_m");
  }
  p = PlannerParams();
  p.mapping.band_max = 0.2;  // below the band's bottom
  EXPECT_THROW(p.validate(), ConfigError);
  p = PlannerParams();
  p.rrt.attempts = 0;
  EXPECT_THROW(p.validate(), ConfigError);
  p = PlannerParams();
  p.optimizer.horizon_segments = 1;  // the back end needs at least one segment beyond the held one
  try {
    p.validate();
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "planner.optimizer.horizon_segments");
  }
}

TEST(Config, HoverRotorSpeedCarriesTheWeight) {
  const VehicleParams v;
  const double w = v.hoverRotorSpeed();
  EXPECT_NEAR(4.0 * v.thrust_coefficient * w * w, v.mass * v.gravity, 1e-9);
}

TEST(Config, NamesAreListedWithSections) {
  NameCollector names("world");
  const WorldParams world;
  WorldParams::fields(world, names);
  const auto& n = names.names();
  EXPECT_NE(std::find(n.begin(), n.end(), "world.physics_rate_hz"), n.end());
  EXPECT_NE(std::find(n.begin(), n.end(), "world.lidar.range_max_m"), n.end());
}

}  // namespace
}  // namespace swarm::config
