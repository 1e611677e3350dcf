// The agent's checks of received samples (agent/node/sample_checks): what a well-formed sample of each topic
// becomes, and that each way a sample can lie is refused with a reason that says what is wrong. The seed
// corpus of the fuzz targets must decode and pass, so that fuzzing starts from samples the agent accepts.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <filesystem>
#include <limits>
#include <thread>

#include "agent/node/sample_checks.hpp"
#include "common/core/paths.hpp"
#include "simulator/core/command_check.hpp"
#include "tests/fuzz/samples.hpp"
#include "tests/support/mission_runner.hpp"

namespace swarm::agent {
namespace {

const Scenario& forest() {
  static const Scenario sc = loadScenarioFile(std::string(SKYSWARM_SOURCE_DIR) + "/scripts/scenarios/forest-3.yaml");
  return sc;
}

SampleLimits limits() { return limitsOf(forest()); }

bool known(std::uint32_t id) { return forest().findAgent(id) != nullptr; }

TEST(SampleChecks, WellFormedSamplesPassAndConvert) {
  OwnState own;
  EXPECT_EQ(checkGroundTruth(test::sampleGroundTruth(forest(), 1, 2.0), limits(), own), "");
  EXPECT_DOUBLE_EQ(own.stamp, 2.0);
  EXPECT_DOUBLE_EQ(own.command_stamp, 1.99);
  LidarScanData scan;
  const LidarScan s = test::sampleScan(forest(), 1, 3);
  EXPECT_EQ(checkScan(s, limits(), scan), "");
  EXPECT_EQ(scan.ranges.size(), s.ranges().size());
  EXPECT_EQ(scan.points.size(), s.points().size());
  EXPECT_GT(scan.points.size(), 100u);
  PoseSample pose;
  EXPECT_EQ(checkPose(test::samplePose(2, 5), pose), "");
  planning::SharedPath path;
  EXPECT_EQ(checkPath(test::samplePath(2, 3), path), "");
  EXPECT_EQ(path.waypoints.size(), 5u);
  planning::SharedTrajectory traj;
  EXPECT_EQ(checkTrajectory(test::sampleTrajectory(2, 4), traj), "");
  EXPECT_NEAR(traj.spline.evaluate(traj.spline.startTime()).y(), 4.0, 1e-9);
  planning::PriorityMessage m;
  EXPECT_EQ(checkPriority(test::samplePriority(2, 1, 1), known, m), "");
  EXPECT_EQ(m.target, 1u);
  EXPECT_EQ(checkClock(test::sampleClock(forest(), 7), limits()), "");
  EXPECT_EQ(sim::commandProblem(test::sampleCommand(forest(), 1, 3), forest().vehicle.rotor_speed_max), "");
}

// A return without its point would be taken for a ray that saw nothing (free space carved over an obstacle);
// a point away from its range would put an obstacle where none was seen; and the ray count is the scenario's.
TEST(SampleChecks, AScanMustHaveOnePointPerReturnAtItsRange) {
  LidarScanData out;
  LidarScan fewer = test::sampleScan(forest(), 1, 3);
  fewer.points().pop_back();
  EXPECT_NE(checkScan(fewer, limits(), out).find("points for"), std::string::npos);
  LidarScan moved = test::sampleScan(forest(), 1, 3);
  moved.points()[10].x(moved.points()[10].x() + 1.0f);
  EXPECT_NE(checkScan(moved, limits(), out).find("not at its ray's range"), std::string::npos);
  LidarScan more_rays = test::sampleScan(forest(), 1, 3);
  more_rays.channels(more_rays.channels() * 700);
  more_rays.ranges().resize(more_rays.ranges().size() * 700, 0.0f);
  EXPECT_NE(checkScan(more_rays, limits(), out).find("the scenario's lidar casts"), std::string::npos);
  LidarScan nan_range = test::sampleScan(forest(), 1, 3);
  nan_range.ranges()[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(checkScan(nan_range, limits(), out), "");
  LidarScan tilted = test::sampleScan(forest(), 1, 3);
  tilted.sensor_orientation().w(2.0);
  EXPECT_NE(checkScan(tilted, limits(), out).find("non-unit"), std::string::npos);
}

TEST(SampleChecks, ImpossibleValuesAreRefusedWithTheirReason) {
  OwnState own;
  GroundTruth g = test::sampleGroundTruth(forest(), 1, 2.0);
  g.velocity().y(std::numeric_limits<double>::infinity());
  EXPECT_NE(checkGroundTruth(g, limits(), own).find("non-finite"), std::string::npos);
  g = test::sampleGroundTruth(forest(), 1, 2.0);
  g.rotor_speed()[2] = 2.0 * forest().vehicle.rotor_speed_max;
  EXPECT_NE(checkGroundTruth(g, limits(), own).find("rotor speed"), std::string::npos);
  g = test::sampleGroundTruth(forest(), 1, 2.0);
  g.command_stamp(2.5);
  EXPECT_NE(checkGroundTruth(g, limits(), own).find("command stamp"), std::string::npos);

  planning::SharedTrajectory traj;
  Trajectory t = test::sampleTrajectory(2, 4);
  t.start_time(1e300);  // finite, but no time of any mission
  EXPECT_NE(checkTrajectory(t, traj).find("time field"), std::string::npos);
  t = test::sampleTrajectory(2, 4);
  t.control_points().resize(3);
  EXPECT_NE(checkTrajectory(t, traj).find("control points"), std::string::npos);

  planning::SharedPath path;
  Path p = test::samplePath(2, 3);
  p.waypoints().clear();
  EXPECT_NE(checkPath(p, path).find("0 waypoints"), std::string::npos);
  p = test::samplePath(2, 3);
  p.waypoints()[1].x(2e6);
  EXPECT_NE(checkPath(p, path).find("waypoint"), std::string::npos);

  planning::PriorityMessage m;
  EXPECT_NE(checkPriority(test::samplePriority(2, 99, 1), known, m).find("agent 99"), std::string::npos);
  Priority heartbeat = test::samplePriority(2, 99, 1);
  heartbeat.kind(PRIORITY_HEARTBEAT);  // names no one
  EXPECT_EQ(checkPriority(heartbeat, known, m), "");

  Clock c = test::sampleClock(forest(), 7);
  c.agents().resize(forest().agents.size() + 1);
  EXPECT_NE(checkClock(c, limits()).find("listing 4 agents"), std::string::npos);
  c = test::sampleClock(forest(), 7);
  c.dt(0.0);
  EXPECT_NE(checkClock(c, limits()), "");

  ControlCommand cmd = test::sampleCommand(forest(), 1, 3);
  cmd.rotor_speed()[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(sim::commandProblem(cmd, forest().vehicle.rotor_speed_max), "non-finite rotor speed");
  EXPECT_FALSE(sim::finiteCommand(cmd));

  const double w_max = forest().vehicle.rotor_speed_max;
  ControlCommand sp = test::sampleSetpointCommand(forest(), 1, 3);
  EXPECT_EQ(sim::commandProblem(sp, w_max), "");
  sp.setpoint().jerk().y(std::numeric_limits<double>::infinity());
  EXPECT_EQ(sim::commandProblem(sp, w_max), "non-finite setpoint");
  EXPECT_FALSE(sim::finiteCommand(sp));
  sp = test::sampleSetpointCommand(forest(), 1, 3);
  sp.setpoint().velocity().x(500.0);
  EXPECT_EQ(sim::commandProblem(sp, w_max), "setpoint derivatives out of range");
  sp = test::sampleSetpointCommand(forest(), 1, 3);
  sp.setpoint().time(sp.header().stamp() - 5.0);
  EXPECT_EQ(sim::commandProblem(sp, w_max), "setpoint time more than 1 s from the command's stamp");
  sp = test::sampleSetpointCommand(forest(), 1, 3);
  sp.kind(static_cast<CommandKind>(7));
  EXPECT_EQ(sim::commandProblem(sp, w_max), "unknown command kind");
}

// The generated type support throws on a bad encapsulation (inside the middleware's receive path, which would
// end the process) and leaves a half-filled sample on a short one; the type the readers register fails both.
TEST(SampleChecks, BytesThatDoNotDecodeAreAFailureNotAnExceptionOrAHalfSample) {
  std::vector<unsigned char> bytes = test::serialize(test::samplePose(2, 5));
  ASSERT_GT(bytes.size(), 8u);
  Pose out;
  EXPECT_TRUE(test::deserialize(bytes.data(), bytes.size(), out));
  std::vector<unsigned char> bad_encapsulation = bytes;
  bad_encapsulation[0] = 0x01;
  EXPECT_NO_THROW(EXPECT_FALSE(test::deserialize(bad_encapsulation.data(), bad_encapsulation.size(), out)));
  EXPECT_TRUE(dds::CheckedType<Pose>::decodes().last_failed);
  EXPECT_FALSE(test::deserialize(bytes.data(), bytes.size() / 2, out));
  EXPECT_TRUE(test::deserialize(bytes.data(), bytes.size(), out));
  EXPECT_FALSE(dds::CheckedType<Pose>::decodes().last_failed);
}

// One type object serves every reader and writer of a topic in a participant, on several threads at once (with
// DDS Security each reader computes the key of every sample it decodes). A key computed while another thread
// computes one must still be its own sample's: mixed keys filed a writer's samples under another agent's
// instance (common/dds/topics.hpp, getKey).
TEST(SampleChecks, KeysComputedOnSeveralThreadsAtOnceStayTheirSamples) {
  dds::CheckedType<Pose> type;
  const std::array<Pose, 2> poses{test::samplePose(2, 5), test::samplePose(3, 5)};
  std::array<eprosima::fastrtps::rtps::InstanceHandle_t, 2> expected;
  for (std::size_t i = 0; i < 2; ++i) ASSERT_TRUE(type.getKey(const_cast<Pose*>(&poses[i]), &expected[i]));
  ASSERT_FALSE(expected[0] == expected[1]);
  std::atomic<int> wrong{0};
  auto compute = [&](std::size_t i) {
    for (int n = 0; n < 1000000; ++n) {
      eprosima::fastrtps::rtps::InstanceHandle_t handle;
      type.getKey(const_cast<Pose*>(&poses[i]), &handle);
      if (!(handle == expected[i])) ++wrong;
    }
  };
  std::thread a(compute, 0);
  std::thread b(compute, 1);
  a.join();
  b.join();
  EXPECT_EQ(wrong.load(), 0);
}

template <class T>
std::vector<T> decodeSeeds(const std::string& topic) {
  std::vector<T> out;
  const std::filesystem::path dir = std::filesystem::path(SKYSWARM_SOURCE_DIR) / "tests/fuzz/corpus" / topic;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string bytes = test::slurp(entry.path().string());
    T sample;
    EXPECT_TRUE(test::deserialize(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), sample))
        << entry.path();
    out.push_back(sample);
  }
  EXPECT_FALSE(out.empty()) << dir;
  return out;
}

TEST(SampleChecks, TheFuzzSeedCorpusDecodesAndPasses) {
  for (const Clock& c : decodeSeeds<Clock>("clock")) EXPECT_EQ(checkClock(c, limits()), "");
  OwnState own;
  for (const GroundTruth& g : decodeSeeds<GroundTruth>("ground_truth")) EXPECT_EQ(checkGroundTruth(g, limits(), own), "");
  LidarScanData scan;
  for (const LidarScan& s : decodeSeeds<LidarScan>("lidar")) EXPECT_EQ(checkScan(s, limits(), scan), "");
  PoseSample pose;
  for (const Pose& p : decodeSeeds<Pose>("pose")) EXPECT_EQ(checkPose(p, pose), "");
  planning::SharedPath path;
  for (const Path& p : decodeSeeds<Path>("path")) EXPECT_EQ(checkPath(p, path), "");
  planning::PriorityMessage m;
  for (const Priority& p : decodeSeeds<Priority>("priority")) EXPECT_EQ(checkPriority(p, known, m), "");
  planning::SharedTrajectory traj;
  for (const Trajectory& t : decodeSeeds<Trajectory>("trajectory")) EXPECT_EQ(checkTrajectory(t, traj), "");
  for (const ControlCommand& c : decodeSeeds<ControlCommand>("control")) {
    EXPECT_EQ(sim::commandProblem(c, forest().vehicle.rotor_speed_max), "");
  }
}

// fastddsgen 2.3 reads a bounded sequence of any length; the type the readers register refuses one past its
// IDL bound as bytes that do not decode.
TEST(SampleChecks, ASequencePastItsIdlBoundDoesNotDecode) {
  Path path = test::samplePath(2, 5);
  path.waypoints(std::vector<Vec3>(MAX_WAYPOINTS));
  Path out;
  std::vector<unsigned char> bytes = test::serialize(path);
  EXPECT_TRUE(test::deserialize(bytes.data(), bytes.size(), out));
  path.waypoints().emplace_back();
  bytes = test::serialize(path);
  EXPECT_FALSE(test::deserialize(bytes.data(), bytes.size(), out));
  EXPECT_TRUE(dds::CheckedType<Path>::decodes().last_failed);

  LidarScan scan = test::sampleScan(forest(), 1, 1);
  scan.points(std::vector<Point3f>(MAX_SCAN_RAYS + 1));
  LidarScan scan_out;
  bytes = test::serialize(scan);
  EXPECT_FALSE(test::deserialize(bytes.data(), bytes.size(), scan_out));
  Trajectory t = test::sampleTrajectory(3, 1);
  t.control_points(std::vector<Vec3>(MAX_CONTROL_POINTS + 1));
  Trajectory t_out;
  bytes = test::serialize(t);
  EXPECT_FALSE(test::deserialize(bytes.data(), bytes.size(), t_out));
  Clock c;
  c.agents(std::vector<AgentTick>(MAX_AGENTS + 1));
  Clock c_out;
  bytes = test::serialize(c);
  EXPECT_FALSE(test::deserialize(bytes.data(), bytes.size(), c_out));
}

}  // namespace
}  // namespace swarm::agent
