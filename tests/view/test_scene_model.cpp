// swarm-view's scene without DDS: made-up samples in, Foxglove messages and the status summary out; bad samples
// dropped and counted; each client's queue bounded.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "view/channel_schemas.hpp"
#include "view/client_queue.hpp"
#include "view/scene_model.hpp"

namespace swarm::view {
namespace {

using nlohmann::json;

Vec3 v3(double x, double y, double z) {
  Vec3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

WorldDescription world() {
  WorldDescription w;
  w.scenario("test");
  w.bounds_min(v3(-10, -10, 0));
  w.bounds_max(v3(10, 10, 4));
  w.d_uav(1.0);
  w.flight_height(1.2);
  w.goal_tolerance(0.5);
  w.vehicle_radius(0.25);
  ObstacleInfo tree;
  tree.shape(OBSTACLE_CYLINDER);
  tree.center(v3(1, 2, 2));
  tree.radius(0.4);
  tree.height(4);
  ObstacleInfo box;
  box.shape(OBSTACLE_BOX);
  box.center(v3(-3, 0, 1));
  box.size(v3(1, 2, 2));
  w.obstacles({tree, box});
  for (std::uint32_t id = 1; id <= 3; ++id) {
    AgentInfo a;
    a.agent_id(id);
    a.start(v3(-8, 3.0 * id, 1.2));
    a.goal(v3(8, 3.0 * id, 1.2));
    w.agents().push_back(a);
  }
  return w;
}

GroundTruth truth(std::uint32_t id, double t, double x, double y, VehicleState state = VEHICLE_FLYING) {
  GroundTruth g;
  g.agent_id(id);
  g.header().stamp(t);
  g.position(v3(x, y, 1.2));
  g.orientation().w(1.0);
  g.state(state);
  return g;
}

const json* entity(const json& update, const std::string& id) {
  for (const json& e : update["entities"]) {
    if (e["id"] == id) return &e;
  }
  return nullptr;
}

TEST(SceneModel, TheWorldSceneHasTheBoundsEveryObstacleAndEveryGoal) {
  SceneModel m;
  ASSERT_TRUE(m.world(world()));
  const json scene = m.worldScene();
  const json* obstacles = entity(scene, "obstacles");
  ASSERT_NE(obstacles, nullptr);
  ASSERT_EQ((*obstacles)["cylinders"].size(), 1u);
  EXPECT_DOUBLE_EQ((*obstacles)["cylinders"][0]["size"]["x"], 0.8);  // the diameter
  EXPECT_DOUBLE_EQ((*obstacles)["cylinders"][0]["size"]["z"], 4.0);
  ASSERT_EQ((*obstacles)["cubes"].size(), 1u);
  EXPECT_DOUBLE_EQ((*obstacles)["cubes"][0]["size"]["y"], 2.0);
  EXPECT_EQ((*entity(scene, "bounds"))["lines"][0]["points"].size(), 24u);  // twelve edges
  const json* goals = entity(scene, "goals");
  ASSERT_EQ((*goals)["spheres"].size(), 3u);
  EXPECT_DOUBLE_EQ((*goals)["spheres"][2]["pose"]["position"]["y"], 9.0);
  EXPECT_EQ(m.agentIds(), (std::vector<std::uint32_t>{1, 2, 3}));
}

TEST(SceneModel, APairCloserThanDuavIsHighlightedAndTheMinimumSeparationKept) {
  SceneModel m;
  m.world(world());
  m.groundTruth(truth(1, 1.0, 0, 0));
  m.groundTruth(truth(2, 1.0, 5, 0));
  m.groundTruth(truth(3, 1.0, 0, 9));
  json summary = m.summary();
  EXPECT_TRUE(summary["close_pairs"].empty());
  EXPECT_DOUBLE_EQ(summary["min_separation"], 5.0);
  m.groundTruth(truth(2, 1.1, 0.6, 0));
  summary = m.summary();
  ASSERT_EQ(summary["close_pairs"].size(), 1u);
  EXPECT_EQ(summary["close_pairs"][0]["a"], 1);
  EXPECT_EQ(summary["close_pairs"][0]["b"], 2);
  EXPECT_NEAR(summary["min_separation"].get<double>(), 0.6, 1e-12);
  const json scene = m.vehicleScene();
  EXPECT_EQ((*entity(scene, "close_pairs"))["lines"].size(), 1u);
  const auto red = [](const json* e) { return (*e)["spheres"][0]["color"]["r"].get<double>() > 0.8; };
  EXPECT_TRUE(red(entity(scene, "vehicle/1")));
  EXPECT_TRUE(red(entity(scene, "vehicle/2")));
  EXPECT_FALSE(red(entity(scene, "vehicle/3")));
  EXPECT_DOUBLE_EQ((*entity(scene, "vehicle/1"))["spheres"][0]["size"]["x"], 1.0);  // d_uav across
  // Apart again: no highlight, but the minimum so far stays.
  m.groundTruth(truth(2, 1.2, 4, 0));
  EXPECT_TRUE(m.summary()["close_pairs"].empty());
  EXPECT_NEAR(m.summary()["min_separation"].get<double>(), 0.6, 1e-12);
}

// swarm/fleet: every vehicle at one tick in one sample. The good vehicles are taken, a bad one is rejected
// alone, and the separation is that of the whole tick.
TEST(SceneModel, AFleetSampleMovesEveryVehicleItCarriesAndRejectsOnlyItsBadOnes) {
  SceneModel m;
  m.world(world());
  FleetTruth f;
  f.header().stamp(2.0);
  f.vehicles({truth(1, 2.0, 0, 0), truth(2, 2.0, 0.7, 0), truth(7, 2.0, 3, 3),
              truth(3, 2.0, std::numeric_limits<double>::quiet_NaN(), 0)});
  EXPECT_EQ(m.fleet(f), (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(m.rejected(), 2u);  // agent 7 is not in the world; agent 3's position is not a number
  EXPECT_DOUBLE_EQ(m.simTime(), 2.0);
  EXPECT_NEAR(m.summary()["min_separation"].get<double>(), 0.7, 1e-12);
  ASSERT_EQ(m.summary()["close_pairs"].size(), 1u);
  const json tf = m.transforms(m.fleet(f));
  ASSERT_EQ(tf["transforms"].size(), 2u);
  EXPECT_EQ(tf["transforms"][1]["child_frame_id"], "agent_2");
  EXPECT_DOUBLE_EQ(tf["transforms"][1]["translation"]["x"], 0.7);
  EXPECT_TRUE(m.transform(3)["transforms"].empty());
}

TEST(SceneModel, BadSamplesAreDroppedCountedAndNeverDrawn) {
  SceneModel m;
  EXPECT_FALSE(m.groundTruth(truth(1, 1.0, 0, 0)));  // before the world: no agent is known
  m.world(world());
  EXPECT_FALSE(m.groundTruth(truth(7, 1.0, 0, 0)));  // not an agent of the world
  EXPECT_FALSE(m.groundTruth(truth(1, 1.0, std::numeric_limits<double>::quiet_NaN(), 0)));
  Trajectory t;
  t.agent_id(1);
  t.order(6);
  t.knot_interval(0.0);
  t.control_points(std::vector<Vec3>(8, v3(0, 0, 1)));
  EXPECT_FALSE(m.trajectory(t));  // a zero knot interval
  Path p;
  p.agent_id(2);
  p.waypoints({v3(0, 0, 1), v3(std::numeric_limits<double>::infinity(), 0, 1)});
  EXPECT_FALSE(m.path(p));
  WorldDescription bad = world();
  bad.d_uav(-1);
  EXPECT_FALSE(m.world(bad));
  EXPECT_EQ(m.rejected(), 6u);
  EXPECT_EQ(m.summary()["rejected_samples"], 6);
  EXPECT_TRUE(m.transform(1)["transforms"].empty());  // nothing seen of vehicle 1
  EXPECT_TRUE((*entity(m.planScene(), "plan/2"))["lines"].empty());
}

TEST(SceneModel, TrailsAreBoundedPlansSampledAndStateChangesLogged) {
  SceneLimits limits;
  limits.trail_points = 10;
  SceneModel m(limits);
  m.world(world());
  for (int i = 0; i < 100; ++i) m.groundTruth(truth(1, 0.01 * i, 0.2 * i, 0));
  Trajectory t;
  t.agent_id(1);
  t.order(6);
  t.start_time(1.0);
  t.knot_interval(0.5);
  std::vector<Vec3> cps;
  for (int i = 0; i < 10; ++i) cps.push_back(v3(i, 0, 1.2));
  t.control_points(cps);
  ASSERT_TRUE(m.trajectory(t));
  const json plans = m.planScene();
  const json* plan = entity(plans, "plan/1");
  ASSERT_EQ((*plan)["lines"].size(), 2u);  // the trail and the trajectory (no path yet)
  EXPECT_EQ((*plan)["lines"][0]["points"].size(), 10u);
  // Five segments of 0.5 s drawn every 0.1 s, and the end.
  EXPECT_EQ((*plan)["lines"][1]["points"].size(), 26u);
  m.takeLogs();
  m.groundTruth(truth(1, 1.0, 20, 0, VEHICLE_CRASHED));
  const auto logs = m.takeLogs();
  ASSERT_EQ(logs.size(), 1u);
  EXPECT_EQ(logs[0]["level"], 4);
  EXPECT_NE(logs[0]["message"].get<std::string>().find("flying -> crashed"), std::string::npos) << logs[0];
  EXPECT_EQ(m.transform(1)["transforms"][0]["child_frame_id"], "agent_1");
  EXPECT_DOUBLE_EQ(m.transform(1)["transforms"][0]["translation"]["x"], 20.0);
}

TEST(SceneModel, AScanIsDecimatedForThePage) {
  SceneLimits limits;
  limits.scan_points = 100;
  SceneModel m(limits);
  m.world(world());
  LidarScan s;
  s.agent_id(1);
  s.header().stamp(2.0);
  std::vector<Point3f> points(1000);
  for (std::size_t i = 0; i < points.size(); ++i) points[i].x(static_cast<float>(i));
  s.points(points);
  const auto cloud = m.pointCloud(s);
  ASSERT_TRUE(cloud.has_value());
  EXPECT_EQ((*cloud)["point_stride"], 12);
  const std::string data = (*cloud)["data"];
  EXPECT_EQ(data.size(), 4 * ((100 * 12 + 2) / 3));  // 100 points of 12 bytes, base64
  s.agent_id(9);
  EXPECT_FALSE(m.pointCloud(s).has_value());
}

TEST(SceneModel, TheRealtimeFactorIsMeasuredFromTheClock) {
  SceneModel m;
  m.world(world());
  Clock c;
  for (int i = 0; i <= 100; ++i) {
    c.header().stamp(0.005 * i);  // half speed: 0.5 s of sim time in 1 s of wall time
    m.clock(c, 100.0 + 0.01 * i);
  }
  EXPECT_NEAR(m.summary()["realtime_factor"].get<double>(), 0.5, 1e-9);
}

TEST(ClientQueue, AFullQueueDropsTheOldestFrameAndCountsIt) {
  ClientQueue q(3);
  for (int i = 0; i < 5; ++i) q.push({std::to_string(i), true});
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.pop().bytes, "2");
  EXPECT_EQ(q.sent(), 1u);
}

TEST(ChannelSchemas, EveryChannelsSchemaIsAnObjectSchemaAndUnknownNamesAreRefused) {
  for (const char* name : {"foxglove.SceneUpdate", "foxglove.FrameTransforms", "foxglove.PointCloud", "foxglove.Log",
                           "skyswarm.ViewSummary", "skyswarm.ViewClient", "swarm::Clock", "swarm::GroundTruth",
                           "swarm::LidarScan", "swarm::ControlCommand", "swarm::CollisionEvent", "swarm::Pose",
                           "swarm::Path", "swarm::Priority", "swarm::Trajectory", "swarm::Status",
                           "swarm::WorldDescription"}) {
    const json s = schemaOf(name);
    EXPECT_EQ(s["type"], "object") << name;
    EXPECT_FALSE(s["required"].empty()) << name;
  }
  EXPECT_THROW(schemaOf("foxglove.Nothing"), std::invalid_argument);
  // What the model writes has every member the schema requires (the protocol test validates the rest live).
  SceneModel m;
  m.world(world());
  const json summary = m.summary();
  const json schema = schemaOf("skyswarm.ViewSummary");
  for (const json& key : schema["required"]) {
    EXPECT_TRUE(summary.contains(key.get<std::string>())) << key;
  }
}

}  // namespace
}  // namespace swarm::view
