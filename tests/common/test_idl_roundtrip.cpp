// Every IDL type survives serialization and deserialization through its generated type support with all
// fields equal, and announces a key where docs/design.md keys the topic on agent_id.
#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "common/dds/topics.hpp"

namespace swarm {
namespace {

Header header(double stamp, unsigned long long seq) {
  Header h;
  h.stamp(stamp);
  h.seq(seq);
  return h;
}
Vec3 vec(double x, double y, double z) {
  Vec3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}
Quat quat(double w, double x, double y, double z) {
  Quat q;
  q.w(w);
  q.x(x);
  q.y(y);
  q.z(z);
  return q;
}
StageTiming timing(unsigned count, double base) {
  StageTiming t;
  t.count(count);
  t.median_ms(base);
  t.p99_ms(base * 2);
  t.max_ms(base * 3);
  t.total_ms(base * count);
  return t;
}

template <class T>
T roundTrip(const T& in) {
  typename dds::TopicTraits<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&in))());
  EXPECT_TRUE(type.serialize(const_cast<T*>(&in), &payload));
  EXPECT_GT(payload.length, 0u);
  T out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

template <class T>
void expectKeyed(const T& sample) {
  typename dds::TopicTraits<T>::PubSubType type;
  EXPECT_TRUE(type.m_isGetKeyDefined);
  eprosima::fastrtps::rtps::InstanceHandle_t a, b, c;
  T same = sample;
  T other = sample;
  same.header().seq(sample.header().seq() + 7);  // not part of the key
  other.agent_id(sample.agent_id() + 1);
  ASSERT_TRUE(type.getKey(const_cast<T*>(&sample), &a));
  ASSERT_TRUE(type.getKey(&same, &b));
  ASSERT_TRUE(type.getKey(&other, &c));
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(IdlRoundTrip, Clock) {
  Clock c;
  c.agent_id(0);
  c.header(header(12.34, 1234));
  c.tick(1234);
  c.dt(0.01);
  c.mode(CLOCK_MODE_REALTIME);
  c.realtime_factor(2.5);
  c.phase(PHASE_RUNNING);
  for (unsigned i = 1; i <= 3; ++i) {
    AgentTick t;
    t.agent_id(i);
    t.live(i != 2);
    t.scan_seq(10 * i);
    t.path_version(i + 1);
    t.trajectory_version(i + 2);
    t.priority_version(i + 3);
    t.status_version(i + 4);
    c.agents().push_back(t);
  }
  EXPECT_EQ(roundTrip(c), c);
  expectKeyed(c);
}

TEST(IdlRoundTrip, GroundTruth) {
  GroundTruth g;
  g.agent_id(3);
  g.header(header(1.5, 150));
  g.position(vec(1, 2, 3));
  g.velocity(vec(-0.5, 0.25, 0.125));
  g.acceleration(vec(0.1, 0.2, -9.7));
  g.orientation(quat(0.5, 0.5, 0.5, 0.5));
  g.angular_velocity(vec(0.01, -0.02, 0.03));
  g.rotor_speed({600.5, 610.25, 620.125, 630.0625});
  g.state(VEHICLE_FAILSAFE);
  g.command_stamp(1.44);
  EXPECT_EQ(roundTrip(g), g);
  expectKeyed(g);
}

TEST(IdlRoundTrip, LidarScanOfFullSize) {
  LidarScan s;
  s.agent_id(2);
  s.header(header(0.1, 1));
  s.sensor_position(vec(1, 2, 1.05));
  s.sensor_orientation(quat(1, 0, 0, 0));
  s.channels(16);
  s.azimuth_count(360);
  s.elevation_min(-0.2617993877991494);
  s.elevation_max(0.2617993877991494);
  s.azimuth_step(0.017453292519943295);
  s.range_min(0.3);
  s.range_max(30.0);
  for (unsigned i = 0; i < 16 * 360; ++i) {
    s.ranges().push_back(i % 7 == 0 ? 0.0f : 0.5f + 0.001f * static_cast<float>(i));
    if (i % 7 != 0) {
      Point3f p;
      p.x(static_cast<float>(i));
      p.y(-static_cast<float>(i) * 0.5f);
      p.z(0.25f);
      s.points().push_back(p);
    }
  }
  const LidarScan out = roundTrip(s);
  EXPECT_EQ(out.ranges().size(), 16u * 360u);
  EXPECT_EQ(out, s);
  expectKeyed(s);
}

TEST(IdlRoundTrip, ControlCommand) {
  ControlCommand c;
  c.agent_id(5);
  c.header(header(3.21, 321));
  c.tick(321);
  c.rotor_speed({100.0, 200.0, 300.0, 400.0});
  c.armed(true);
  c.path_version(4);
  c.trajectory_version(9);
  c.priority_version(2);
  c.status_version(11);
  EXPECT_EQ(roundTrip(c), c);
  expectKeyed(c);
}

TEST(IdlRoundTrip, CollisionEvent) {
  CollisionEvent e;
  e.agent_id(1);
  e.header(header(20.0, 3));
  e.kind(COLLISION_INTER_AGENT);
  e.other_agent_id(2);
  e.obstacle_index(0);
  e.position(vec(5, 5, 1));
  e.relative_speed(1.75);
  EXPECT_EQ(roundTrip(e), e);
  expectKeyed(e);
}

TEST(IdlRoundTrip, Pose) {
  Pose p;
  p.agent_id(7);
  p.header(header(4.0, 400));
  p.position(vec(1, -1, 2));
  p.velocity(vec(0.5, 0, 0));
  p.orientation(quat(0.7071067811865476, 0, 0, 0.7071067811865476));
  p.position_sigma(0.05);
  EXPECT_EQ(roundTrip(p), p);
  expectKeyed(p);
}

TEST(IdlRoundTrip, Path) {
  Path p;
  p.agent_id(2);
  p.header(header(6.0, 6));
  p.version(6);
  p.priority(-3);
  p.altitude(1.25);
  for (int i = 0; i < 12; ++i) p.waypoints().push_back(vec(i, i * 0.5, 1.25));
  p.goal(vec(11, 5.5, 1.25));
  p.reaches_goal(true);
  EXPECT_EQ(roundTrip(p), p);
  expectKeyed(p);
}

TEST(IdlRoundTrip, Priority) {
  Priority p;
  p.agent_id(3);
  p.header(header(7.5, 2));
  p.version(2);
  p.level(3);
  p.kind(PRIORITY_REPLAN_REQUEST);
  p.target_agent_id(1);
  p.conflict_path_version(4);
  p.escalation(2);
  p.reason("paths cross 2.1 m ahead");
  EXPECT_EQ(roundTrip(p), p);
  expectKeyed(p);
}

TEST(IdlRoundTrip, Trajectory) {
  Trajectory t;
  t.agent_id(1);
  t.header(header(8.0, 16));
  t.version(16);
  t.path_version(3);
  t.order(6);
  t.start_time(7.5);
  t.knot_interval(0.5);
  for (int i = 0; i < 20; ++i) t.control_points().push_back(vec(i * 0.25, 0.1 * i * i, 1.0));
  t.emergency(false);
  EXPECT_EQ(roundTrip(t), t);
  expectKeyed(t);
}

TEST(IdlRoundTrip, Status) {
  Status s;
  s.agent_id(4);
  s.header(header(9.0, 9));
  s.version(9);
  s.state(AGENT_EMERGENCY);
  s.goal_reached(false);
  s.distance_to_goal(12.5);
  s.detail("waiting for agent 2 to pass");
  s.mapping(timing(90, 1.5));
  s.frontend(timing(18, 0.8));
  s.backend(timing(18, 0.9));
  s.control(timing(900, 0.05));
  s.rejected_samples(3);
  s.replans(18);
  EXPECT_EQ(roundTrip(s), s);
  expectKeyed(s);
}

}  // namespace
}  // namespace swarm
