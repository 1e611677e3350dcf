// The scenario loader: every class of bad input is refused naming file, key and reason; valid input loads
// with the right values; the same seed gives the same forest.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/scenario/scenario.hpp"
#include "tests/support/test_domain.hpp"

namespace swarm {
namespace {

// A minimal valid scenario; each bad case edits one thing in it.
const char* kBase = R"(name: base
seed: 1
world:
  bounds: {min: [0, 0, 0], max: [20, 10, 5]}
  obstacles:
    - {type: box, center: [10, 5, 2], size: [2, 2, 4]}
    - {type: cylinder, center: [15, 2, 2], radius: 0.5, height: 4}
agents:
  - {id: 1, priority: 1, start: [1, 2, 1], goal: [19, 8, 1]}
  - {id: 2, priority: 2, start: [1, 8, 1], goal: [19, 2, 1]}
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  if (pos == std::string::npos) throw std::logic_error("test bug: '" + from + "' not in the base scenario");
  return text.replace(pos, from.size(), to);
}

TEST(Scenario, BaseIsValid) {
  const Scenario sc = parseScenario(kBase, "base.yaml");
  EXPECT_EQ(sc.name, "base");
  ASSERT_EQ(sc.agents.size(), 2u);
  EXPECT_EQ(sc.obstacles.size(), 2u);
}

struct BadCase {
  const char* label;
  std::string yaml;
  const char* key;      // expected ScenarioError::key()
  const char* reason;   // expected to be contained in reason()
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.label; }

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, IsRefusedNamingFileKeyAndReason) {
  const BadCase& c = GetParam();
  try {
    parseScenario(c.yaml, "bad.yaml");
    FAIL() << "accepted: " << c.label;
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.key(), c.key) << e.what();
    EXPECT_NE(e.reason().find(c.reason), std::string::npos) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("bad.yaml", 0), 0u) << what;
    EXPECT_NE(what.find(c.key), std::string::npos) << what;
  }
}

const BadCase kBadCases[] = {
    // missing required keys
    {"no_name", replaced(kBase, "name: base\n", ""), "name", "required key is missing"},
    {"no_seed", replaced(kBase, "seed: 1\n", ""), "seed", "required key is missing"},
    {"no_bounds", replaced(kBase, "  bounds: {min: [0, 0, 0], max: [20, 10, 5]}\n", ""), "world.bounds",
     "required key is missing"},
    {"no_agents", std::string(kBase).substr(0, std::string(kBase).find("agents:")), "agents",
     "required key is missing"},
    {"no_goal", replaced(kBase, ", goal: [19, 8, 1]", ""), "agents[0].goal", "required key is missing"},
    {"no_cylinder_radius", replaced(kBase, "radius: 0.5, ", ""), "world.obstacles[1].radius",
     "required key is missing"},
    // unknown keys, at every level
    {"unknown_top", std::string(kBase) + "colour: red\n", "colour", "unknown key"},
    {"unknown_world", replaced(kBase, "world:\n", "world:\n  gravity_on_mars: 3.7\n"), "world.gravity_on_mars",
     "unknown key"},
    {"unknown_agent", replaced(kBase, "{id: 1,", "{id: 1, speed: 3,"), "agents[0].speed", "unknown key"},
    {"unknown_obstacle", replaced(kBase, "{type: box,", "{type: box, yaw: 1,"), "world.obstacles[0].yaw",
     "unknown key"},
    {"unknown_planner", std::string(kBase) + "planner: {vmax: 2}\n", "planner.vmax", "unknown key"},
    {"unknown_controller", std::string(kBase) + "planner: {controller: {gain: 3}}\n", "planner.controller.gain",
     "unknown key"},
    {"controller_out_of_range", std::string(kBase) + "planner: {controller: {max_tilt_deg: 95}}\n",
     "planner.controller.max_tilt_deg", "outside"},
    {"unknown_lidar", replaced(kBase, "world:\n", "world:\n  lidar: {beams: 3}\n"), "world.lidar.beams",
     "unknown key"},
    {"unknown_obstacle_type", replaced(kBase, "type: box", "type: sphere"), "world.obstacles[0].type",
     "not an obstacle type"},
    // wrong types
    {"seed_text", replaced(kBase, "seed: 1", "seed: lots"), "seed", "not an integer"},
    {"seed_fraction", replaced(kBase, "seed: 1", "seed: 1.5"), "seed", "not an integer"},
    {"id_text", replaced(kBase, "{id: 1,", "{id: one,"), "agents[0].id", "not an integer"},
    {"start_scalar", replaced(kBase, "start: [1, 2, 1]", "start: 1"), "agents[0].start", "list of 3 numbers"},
    {"start_two_numbers", replaced(kBase, "start: [1, 2, 1]", "start: [1, 2]"), "agents[0].start",
     "list of 3 numbers"},
    {"coordinate_text", replaced(kBase, "start: [1, 2, 1]", "start: [1, two, 1]"), "agents[0].start[1]",
     "not a number"},
    {"agents_not_list", replaced(kBase, "agents:\n", "agents: 3\nunused:\n"), "agents", "must be a list"},
    {"world_not_map", replaced(kBase, "world:\n", "world: 5\nold_world:\n"), "world",
     "mapping"},
    {"planner_text", std::string(kBase) + "planner: {v_max: fast}\n", "planner.v_max", "not a number"},
    {"planner_choice", std::string(kBase) + "planner: {front_end: astar}\n", "planner.front_end",
     "not one of"},
    // NaN and infinity
    {"nan_coordinate", replaced(kBase, "start: [1, 2, 1]", "start: [.nan, 2, 1]"), "agents[0].start[0]", "finite"},
    {"inf_coordinate", replaced(kBase, "goal: [19, 8, 1]", "goal: [19, .inf, 1]"), "agents[0].goal[1]", "finite"},
    {"nan_param", std::string(kBase) + "mission: {timeout_s: .nan}\n", "mission.timeout_s", "finite"},
    {"neg_inf_bounds", replaced(kBase, "min: [0, 0, 0]", "min: [-.inf, 0, 0]"), "world.bounds.min[0]", "finite"},
    // out of range parameters
    {"v_max_zero", std::string(kBase) + "planner: {v_max: 0}\n", "planner.v_max", "outside"},
    {"physics_too_slow", replaced(kBase, "world:\n", "world:\n  physics_rate_hz: 100\n"), "world.physics_rate_hz",
     "outside"},
    {"mass_negative", std::string(kBase) + "vehicle: {mass_kg: -1}\n", "vehicle.mass_kg", "outside"},
    {"box_flat", replaced(kBase, "size: [2, 2, 4]", "size: [2, 0, 4]"), "world.obstacles[0].size", "> 0"},
    {"bounds_inverted", replaced(kBase, "max: [20, 10, 5]", "max: [20, -10, 5]"), "world.bounds.max", "exceed"},
    // impossible geometry
    {"start_in_box", replaced(kBase, "start: [1, 2, 1]", "start: [10, 5, 1]"), "agents[0].start", "inside"},
    {"goal_in_cylinder", replaced(kBase, "goal: [19, 8, 1]", "goal: [15, 2, 1]"), "agents[0].goal", "inside"},
    {"start_touching_box", replaced(kBase, "start: [1, 2, 1]", "start: [8.9, 5, 1]"), "agents[0].start",
     "too close"},
    {"start_above_box", replaced(kBase, "start: [1, 2, 1]", "start: [10, 5, 4.6]"), "agents[0].start",
     "inside"},
    {"start_out_of_bounds", replaced(kBase, "start: [1, 2, 1]", "start: [-3, 2, 1]"), "agents[0].start",
     "out of bounds"},
    {"goal_above_ceiling", replaced(kBase, "goal: [19, 8, 1]", "goal: [19, 8, 5.5]"), "agents[0].goal",
     "out of bounds"},
    {"duplicate_id", replaced(kBase, "{id: 2,", "{id: 1,"), "agents[1].id", "duplicate agent id"},
    {"overlapping_starts", replaced(kBase, "start: [1, 8, 1]", "start: [1.3, 2, 1]"), "agents[1].start",
     "overlaps agents[0].start"},
    {"overlapping_goals", replaced(kBase, "goal: [19, 2, 1]", "goal: [19, 8.2, 1]"), "agents[1].goal",
     "overlaps agents[0].goal"},
    {"world_id_zero", replaced(kBase, "{id: 1,", "{id: 0,"), "agents[0].id", "0 is the world"},
    {"empty_agents", std::string(kBase).substr(0, std::string(kBase).find("agents:")) + "agents: []\n", "agents",
     "at least one agent"},
    {"forest_too_dense",
     replaced(kBase, "world:\n",
              "world:\n  forest: {count: 500, min: [0, 0], max: [3, 3], radius: [0.3, 0.4], height: [3, 4], "
              "clearance: 5}\n"),
     "world.forest", "could place only"},
    {"forest_bad_radius",
     replaced(kBase, "world:\n", "world:\n  forest: {count: 5, min: [0, 0], max: [9, 9], radius: [0.7, 0.3], "
                                 "height: [3, 4]}\n"),
     "world.forest.radius", "lo <= hi"},
    // a frozen front end's waypoints
    {"guidance_scalar", replaced(kBase, "goal: [19, 8, 1]}", "goal: [19, 8, 1], guidance: 3}"), "agents[0].guidance",
     "list of [x, y] waypoints"},
    {"guidance_point_3d", replaced(kBase, "goal: [19, 8, 1]}", "goal: [19, 8, 1], guidance: [[5, 5], [6, 6, 1]]}"),
     "agents[0].guidance[1]", "list of 2 numbers"},
    {"guidance_nan", replaced(kBase, "goal: [19, 8, 1]}", "goal: [19, 8, 1], guidance: [[5, .nan]]}"),
     "agents[0].guidance[0][1]", "finite"},
    {"guidance_out_of_bounds", replaced(kBase, "goal: [19, 8, 1]}", "goal: [19, 8, 1], guidance: [[5, 5], [25, 5]]}"),
     "agents[0].guidance[1]", "out of world.bounds"},
    // not YAML / empty
    {"not_yaml", "name: [unclosed\n", "(file)", "not valid YAML"},
    {"empty", "", "(file)", "empty"},
};

INSTANTIATE_TEST_SUITE_P(EveryClass, BadScenario, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& p) { return std::string(p.param.label); });

TEST(Scenario, GuidanceFreezesTheWaypointsAndAnEmptyListTheStraightLine) {
  const Scenario sc = parseScenario(
      replaced(replaced(kBase, "goal: [19, 8, 1]}", "goal: [19, 8, 1], guidance: [[5, 2], [12, 8.5]]}"),
               "goal: [19, 2, 1]}", "goal: [19, 2, 1], guidance: []}"),
      "guided.yaml");
  ASSERT_TRUE(sc.agents[0].guidance.has_value());
  ASSERT_EQ(sc.agents[0].guidance->size(), 2u);
  EXPECT_EQ((*sc.agents[0].guidance)[1], Eigen::Vector2d(12, 8.5));
  ASSERT_TRUE(sc.agents[1].guidance.has_value());
  EXPECT_TRUE(sc.agents[1].guidance->empty());
  EXPECT_FALSE(parseScenario(kBase, "base.yaml").agents[0].guidance.has_value());
}

TEST(Scenario, ErrorCarriesTheLineOfTheKey) {
  try {
    parseScenario(replaced(kBase, "start: [1, 2, 1]", "start: [1, two, 1]"), "bad.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 9);  // the first agent's line
    EXPECT_NE(std::string(e.what()).find("bad.yaml:9: agents[0].start[1]"), std::string::npos) << e.what();
  }
}

TEST(Scenario, UnreadableFilesAreRefusedNamingTheFile) {
  const std::string missing = "/nonexistent/dir/scenario.yaml";
  try {
    loadScenarioFile(missing);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), missing);
    EXPECT_NE(e.reason().find("cannot be read"), std::string::npos);
  }
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    loadScenarioFile(dir);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), dir);
    EXPECT_NE(e.reason().find("directory"), std::string::npos);
  }
}

TEST(Scenario, ValidFileLoadsWithTheRightValues) {
  const Scenario sc = loadScenarioFile(test::dataPath("scenarios/valid_forest.yaml"));
  EXPECT_EQ(sc.name, "valid-forest");
  EXPECT_EQ(sc.seed, 7u);
  EXPECT_EQ(sc.bounds.min, Eigen::Vector3d(-2, -12, 0));
  EXPECT_EQ(sc.bounds.max, Eigen::Vector3d(42, 12, 5));
  ASSERT_EQ(sc.obstacles.size(), 42u);  // 2 explicit + 40 trees
  EXPECT_EQ(sc.obstacles[0].shape, Obstacle::Shape::kBox);
  EXPECT_EQ(sc.obstacles[0].size, Eigen::Vector3d(2, 2, 4));
  EXPECT_EQ(sc.obstacles[1].shape, Obstacle::Shape::kCylinder);
  EXPECT_DOUBLE_EQ(sc.obstacles[1].radius, 0.5);
  EXPECT_FALSE(sc.obstacles[1].from_forest);
  EXPECT_TRUE(sc.obstacles[2].from_forest);
  ASSERT_EQ(sc.agents.size(), 3u);
  EXPECT_EQ(sc.agents[1].id, 2u);
  EXPECT_EQ(sc.agents[1].priority, 2);
  EXPECT_EQ(sc.agents[1].start, Eigen::Vector3d(0, 0, 1.2));
  EXPECT_EQ(sc.agents[2].goal, Eigen::Vector3d(40, -6, 1.0));
  EXPECT_DOUBLE_EQ(sc.mission.timeout_s, 90.0);
  EXPECT_DOUBLE_EQ(sc.mission.goal_tolerance_m, 0.4);
  EXPECT_DOUBLE_EQ(sc.world.physics_rate_hz, 500.0);
  EXPECT_EQ(sc.world.substeps(), 5);
  EXPECT_DOUBLE_EQ(sc.world.lidar.azimuth_step_deg, 2.0);
  EXPECT_EQ(sc.world.lidar.azimuthCount(), 180);
  EXPECT_DOUBLE_EQ(sc.world.lidar.range_max, 20.0);
  EXPECT_DOUBLE_EQ(sc.world.lidar.elevation_min_deg, -15.0);  // default kept
  EXPECT_DOUBLE_EQ(sc.vehicle.mass, 1.4);
  EXPECT_DOUBLE_EQ(sc.vehicle.radius, 0.25);                  // default kept
  EXPECT_DOUBLE_EQ(sc.planner.v_max, 2.0);
  EXPECT_EQ(sc.planner.front_end, "plain");
  EXPECT_EQ(sc.planner.back_end, "proposed");
  EXPECT_DOUBLE_EQ(sc.planner.controller.kp_xy, 5.0);
  EXPECT_DOUBLE_EQ(sc.planner.controller.kv_xy, config::ControllerParams().kv_xy);  // default kept
  ASSERT_NE(sc.findAgent(3), nullptr);
  EXPECT_EQ(sc.findAgent(3)->priority, 3);
  EXPECT_EQ(sc.findAgent(9), nullptr);
}

TEST(Scenario, ForestIsInsideItsAreaWithinSpecAndClearOfStartsAndGoals) {
  const Scenario sc = loadScenarioFile(test::dataPath("scenarios/valid_forest.yaml"));
  const ForestSpec& f = *sc.forest;
  for (const Obstacle& t : sc.obstacles) {
    if (!t.from_forest) continue;
    EXPECT_EQ(t.shape, Obstacle::Shape::kCylinder);
    EXPECT_GE(t.center.x(), f.min.x());
    EXPECT_LE(t.center.x(), f.max.x());
    EXPECT_GE(t.center.y(), f.min.y());
    EXPECT_LE(t.center.y(), f.max.y());
    EXPECT_GE(t.radius, f.radius_min);
    EXPECT_LE(t.radius, f.radius_max);
    EXPECT_GE(t.height, f.height_min);
    EXPECT_LE(t.height, f.height_max);
    EXPECT_DOUBLE_EQ(t.center.z() - 0.5 * t.height, sc.bounds.min.z());  // standing on the ground
    for (const AgentSpec& a : sc.agents) {
      EXPECT_GE(t.horizontalDistance(a.start.head<2>()), f.clearance);
      EXPECT_GE(t.horizontalDistance(a.goal.head<2>()), f.clearance);
    }
  }
}

TEST(Scenario, SameSeedSameForestOtherSeedOtherForest) {
  const std::string text = replaced(kBase, "world:\n",
                                    "world:\n  forest: {count: 30, min: [3, 0], max: [17, 10], radius: [0.2, 0.4], "
                                    "height: [2, 4], clearance: 0.8}\n");
  const Scenario a = parseScenario(text, "a.yaml");
  const Scenario b = parseScenario(text, "b.yaml");
  const Scenario c = parseScenario(replaced(text, "seed: 1", "seed: 2"), "c.yaml");
  ASSERT_EQ(a.obstacles.size(), 32u);
  ASSERT_EQ(b.obstacles.size(), a.obstacles.size());
  ASSERT_EQ(c.obstacles.size(), a.obstacles.size());
  int differing = 0;
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    EXPECT_EQ(a.obstacles[i].center, b.obstacles[i].center);
    EXPECT_EQ(a.obstacles[i].radius, b.obstacles[i].radius);
    EXPECT_EQ(a.obstacles[i].height, b.obstacles[i].height);
    if (a.obstacles[i].center != c.obstacles[i].center) ++differing;
  }
  EXPECT_EQ(differing, 30);
}

TEST(Scenario, ForestIsTheSameOnEveryMachine) {
  // mt19937_64's output is fixed by the C++ standard and the draws are our own, so these numbers hold on any
  // platform; a change here changes every shipped scenario's forest.
  ForestSpec spec;
  spec.count = 2;
  spec.min = Eigen::Vector2d(0, 0);
  spec.max = Eigen::Vector2d(10, 10);
  spec.clearance = 0.0;
  Bounds bounds;
  bounds.max = Eigen::Vector3d(10, 10, 5);
  const auto trees = generateForest(spec, 42, bounds, {}, "x");
  ASSERT_EQ(trees.size(), 2u);
  const auto again = generateForest(spec, 42, bounds, {}, "x");
  EXPECT_EQ(trees[0].center, again[0].center);
  EXPECT_EQ(trees[1].radius, again[1].radius);
  // Golden values recorded from this implementation.
  EXPECT_NEAR(trees[0].center.x(), 6.4741962576569083, 1e-12);
  EXPECT_NEAR(trees[0].center.y(), 2.0476636229025824, 1e-12);
}

TEST(Obstacle, SignedDistanceMatchesGeometry) {
  Obstacle box;
  box.center = Eigen::Vector3d(0, 0, 2);
  box.size = Eigen::Vector3d(2, 4, 4);
  EXPECT_DOUBLE_EQ(box.signedDistance({3, 0, 2}), 2.0);
  EXPECT_DOUBLE_EQ(box.signedDistance({0, 0, 2}), -1.0);
  EXPECT_DOUBLE_EQ(box.signedDistance({4, 6, 2}), 5.0);  // past an edge: (3, 4) -> 5
  Obstacle cyl;
  cyl.shape = Obstacle::Shape::kCylinder;
  cyl.center = Eigen::Vector3d(1, 1, 2);
  cyl.radius = 0.5;
  cyl.height = 4;
  EXPECT_DOUBLE_EQ(cyl.signedDistance({3, 1, 2}), 1.5);
  EXPECT_DOUBLE_EQ(cyl.signedDistance({1, 1, 2}), -0.5);
  EXPECT_DOUBLE_EQ(cyl.signedDistance({1, 1, 7}), 3.0);
  EXPECT_NEAR(cyl.signedDistance({4.5, 1, 8}), 5.0, 1e-12);  // rim: (3, 4) -> 5
}

}  // namespace
}  // namespace swarm
