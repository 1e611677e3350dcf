// TimingStats' histogram quantiles and merging; the agent_id content filter reading real payloads.
#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "common/core/timing_stats.hpp"
#include "common/dds/agent_filter.hpp"
#include "common/dds/topics.hpp"

namespace swarm {
namespace {

TEST(TimingStats, QuantilesWithinOneBinAndExactMax) {
  TimingStats s;
  for (int i = 1; i <= 1000; ++i) s.add(0.01 * i);  // 0.01 .. 10 ms, median 5.005
  EXPECT_EQ(s.count(), 1000u);
  EXPECT_NEAR(s.quantileMs(0.5), 5.0, 5.0 * 0.13);  // one bin is 12 % wide
  EXPECT_NEAR(s.quantileMs(0.99), 9.9, 9.9 * 0.13);
  EXPECT_DOUBLE_EQ(s.maxMs(), 10.0);
  EXPECT_NEAR(s.meanMs(), 5.005, 1e-9);
  s.add(std::nan(""));
  s.add(-1.0);
  EXPECT_EQ(s.count(), 1000u);  // not durations
}

TEST(TimingStats, MergingIsLikeAddingEverything) {
  TimingStats a, b, all;
  for (int i = 0; i < 100; ++i) {
    a.add(0.1 * i);
    all.add(0.1 * i);
    b.add(3.0 + i);
    all.add(3.0 + i);
  }
  a.merge(b);
  EXPECT_EQ(a.count(), all.count());
  EXPECT_DOUBLE_EQ(a.totalMs(), all.totalMs());
  EXPECT_EQ(a.bins(), all.bins());
  EXPECT_DOUBLE_EQ(a.quantileMs(0.5), all.quantileMs(0.5));
  const TimingStats c = TimingStats::fromParts(a.count(), a.totalMs(), a.maxMs(), a.bins());
  EXPECT_DOUBLE_EQ(c.quantileMs(0.9), a.quantileMs(0.9));
}

template <class T>
eprosima::fastrtps::rtps::SerializedPayload_t serialize(T sample) {
  typename dds::TopicTraits<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return payload;
}

TEST(AgentFilter, ReadsTheAgentIdOfEveryType) {
  auto check = [](auto sample) {
    sample.agent_id(0x01020304u);
    const auto payload = serialize(sample);
    unsigned id = 0;
    ASSERT_TRUE(dds::AgentIdFilterFactory::agentIdOf(payload.data, payload.length, id));
    EXPECT_EQ(id, 0x01020304u);
  };
  check(LidarScan());
  check(GroundTruth());
  check(Clock());
  check(ControlCommand());
  check(Pose());
  check(Path());
  check(Priority());
  check(Trajectory());
  check(Status());
  check(CollisionEvent());
  unsigned id = 0;
  const unsigned char short_payload[4] = {0, 1, 0, 0};
  EXPECT_FALSE(dds::AgentIdFilterFactory::agentIdOf(short_payload, 4, id));
  const unsigned char unknown[12] = {0, 0x42, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_FALSE(dds::AgentIdFilterFactory::agentIdOf(unknown, 12, id));
  const unsigned char big_endian[8] = {0, 0, 0, 0, 0, 0, 0, 7};
  ASSERT_TRUE(dds::AgentIdFilterFactory::agentIdOf(big_endian, 8, id));
  EXPECT_EQ(id, 7u);
}

}  // namespace
}  // namespace swarm
