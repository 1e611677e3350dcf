#pragma once
// The DDS contract of docs/design.md in one place: which IDL type travels on which topic. Writers and readers take
// their QoS from the profile of the same name in deploy/qos/skyswarm_qos.xml.

#include <fastcdr/exceptions/Exception.h>

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <vector>

#include "common/types/wire_limits.hpp"
#include "idl/agent.h"
#include "idl/agentPubSubTypes.h"
#include "idl/world.h"
#include "idl/worldPubSubTypes.h"

namespace swarm::dds {

template <class T>
struct TopicTraits;

// `per_agent`: one vehicle's data, written in that agent's partition (agentPartition(agent_id), see
// participant.hpp); otherwise the world's, in the default partition.
#define SKYSWARM_TOPIC(Type, topic_name, per_agent)                                     \
  template <>                                                                           \
  struct TopicTraits<::swarm::Type> {                                                   \
    using PubSubType = ::swarm::Type##PubSubType;                                       \
    static constexpr const char* kTopic = topic_name;                                   \
    static constexpr const char* kTypeName = "swarm::" #Type;                           \
    static constexpr bool kPerAgent = per_agent;                                        \
    static std::uint32_t key(const ::swarm::Type& sample) { return sample.agent_id(); } \
  };

SKYSWARM_TOPIC(Clock, "swarm/clock", false)
SKYSWARM_TOPIC(GroundTruth, "swarm/ground_truth", true)
SKYSWARM_TOPIC(LidarScan, "swarm/lidar", true)
SKYSWARM_TOPIC(ControlCommand, "swarm/control", true)
SKYSWARM_TOPIC(CollisionEvent, "swarm/collision", false)
SKYSWARM_TOPIC(Pose, "swarm/pose", true)
SKYSWARM_TOPIC(Path, "swarm/path", true)
SKYSWARM_TOPIC(Priority, "swarm/priority", true)
SKYSWARM_TOPIC(Trajectory, "swarm/trajectory", true)
SKYSWARM_TOPIC(Status, "swarm/status", true)
SKYSWARM_TOPIC(WorldDescription, "swarm/world", false)
SKYSWARM_TOPIC(FleetTruth, "swarm/fleet", false)

#undef SKYSWARM_TOPIC

static_assert(::swarm::MAX_AGENTS == wire::kMaxAgents && ::swarm::MAX_SCAN_RAYS == wire::kMaxScanRays &&
                  ::swarm::MAX_WAYPOINTS == wire::kMaxWaypoints &&
                  ::swarm::MAX_CONTROL_POINTS == wire::kMaxControlPoints &&
                  ::swarm::MAX_OBSTACLES == wire::kMaxObstacles,
              "idl/common.idl and common/types/wire_limits.hpp must declare the same bounds");

// Whether every sequence of `sample` is within its IDL bound. fastddsgen 2.3 reads and writes a bounded
// sequence of any length (the bound only sizes the type's largest serialized size), so Writer and
// CheckedType check it.
template <class T>
bool withinBounds(const T&) {
  return true;  // no sequence
}
inline bool withinBounds(const ::swarm::Clock& c) { return c.agents().size() <= MAX_AGENTS; }
inline bool withinBounds(const ::swarm::LidarScan& s) {
  return s.ranges().size() <= MAX_SCAN_RAYS && s.points().size() <= MAX_SCAN_RAYS;
}
inline bool withinBounds(const ::swarm::Path& p) { return p.waypoints().size() <= MAX_WAYPOINTS; }
inline bool withinBounds(const ::swarm::Trajectory& t) { return t.control_points().size() <= MAX_CONTROL_POINTS; }
inline bool withinBounds(const ::swarm::WorldDescription& w) {
  return w.obstacles().size() <= MAX_OBSTACLES && w.agents().size() <= MAX_AGENTS;
}
inline bool withinBounds(const ::swarm::FleetTruth& f) { return f.vehicles().size() <= MAX_AGENTS; }

// The type support every reader and writer registers: the generated one, made safe for samples off the wire.
// The generated deserialize() lets Fast CDR's BadParamException (a malformed encapsulation) escape, which
// would end the process from inside the middleware's receive path. Here it, and a sequence past its bound,
// end as a failed decode, which Fast DDS 2.9.1 answers by skipping the sample: take_next_sample() goes on to
// the next one or returns NO_DATA. Nothing else tells the reader, so the failures on each thread are counted
// here (decodes()), and the reader counts them as malformed (Reader::malformed()). A sample handed over
// although its decode failed (last_failed) is dropped too.
template <class T>
class CheckedType : public TopicTraits<T>::PubSubType {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = TopicTraits<T>::PubSubType::deserialize(payload, data) && withinBounds(*static_cast<T*>(data));
    } catch (const eprosima::fastcdr::exception::Exception&) {
      ok = false;
    }
    Decodes& d = decodes();
    d.last_failed = !ok;
    if (!ok) ++d.failed;
    return ok;
  }
  // The generated getKey() serialises the key into a buffer of the type object, and one type object serves
  // every reader and writer of T in the participant: the application's thread computes the key of each sample
  // it writes, and with DDS Security a receive thread computes the key of each sample it takes into a reader's
  // history. Unguarded, two keys computed at once mix: a writer then files its own sample under another
  // agent's instance, where KEEP_LAST never replaces it, and from then on sends, with every heartbeat, a GAP
  // from that old sample to the newest one, which every reader walks one sequence number at a time. An
  // eight-vehicle secure mission (circle-8, lockstep) slowed from 0.6x to 0.1x real time and lost agents.
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5 = false) override {
    std::lock_guard<std::mutex> lock(key_mutex_);
    return TopicTraits<T>::PubSubType::getKey(data, handle, force_md5);
  }
  // The decodes of T on this thread: how many failed, and whether the last one did.
  struct Decodes {
    std::uint64_t failed = 0;
    bool last_failed = false;
  };
  static Decodes& decodes() {
    thread_local Decodes d;
    return d;
  }

 private:
  std::mutex key_mutex_;
};

// A sample as CDR bytes (encapsulation first), as the type support serializes it, and back. The decode is
// CheckedType's: false for bytes that are not a well-formed sample of T within its bounds.
template <class T>
std::vector<std::uint8_t> toCdr(T& sample) {
  thread_local CheckedType<T> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  if (!type.serialize(&sample, &payload)) return {};
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}
template <class T>
bool fromCdr(const std::vector<std::uint8_t>& cdr, T& sample) {
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::copy(cdr.begin(), cdr.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(cdr.size());
  thread_local CheckedType<T> type;
  return type.deserialize(&payload, &sample);
}

}  // namespace swarm::dds
