#pragma once
// The DDS contract of docs/design.md in one place: which IDL type travels on which topic. Writers and readers take
// their QoS from the profile of the same name in deploy/qos/skyswarm_qos.xml.

#include <fastcdr/exceptions/Exception.h>

#include <cstdint>

#include "idl/agent.h"
#include "idl/agentPubSubTypes.h"
#include "idl/world.h"
#include "idl/worldPubSubTypes.h"

namespace swarm::dds {

template <class T>
struct TopicTraits;

#define SKYSWARM_TOPIC(Type, topic_name)                                                \
  template <>                                                                           \
  struct TopicTraits<::swarm::Type> {                                                   \
    using PubSubType = ::swarm::Type##PubSubType;                                       \
    static constexpr const char* kTopic = topic_name;                                   \
    static constexpr const char* kTypeName = "swarm::" #Type;                           \
    static std::uint32_t key(const ::swarm::Type& sample) { return sample.agent_id(); } \
  };

SKYSWARM_TOPIC(Clock, "swarm/clock")
SKYSWARM_TOPIC(GroundTruth, "swarm/ground_truth")
SKYSWARM_TOPIC(LidarScan, "swarm/lidar")
SKYSWARM_TOPIC(ControlCommand, "swarm/control")
SKYSWARM_TOPIC(CollisionEvent, "swarm/collision")
SKYSWARM_TOPIC(Pose, "swarm/pose")
SKYSWARM_TOPIC(Path, "swarm/path")
SKYSWARM_TOPIC(Priority, "swarm/priority")
SKYSWARM_TOPIC(Trajectory, "swarm/trajectory")
SKYSWARM_TOPIC(Status, "swarm/status")

#undef SKYSWARM_TOPIC

// The type support every reader and writer registers: the generated one, made safe for samples off the wire.
// The generated deserialize() lets Fast CDR's BadParamException (a malformed encapsulation) escape, which
// would end the process from inside the middleware's receive path, and Fast DDS 2.9 ignores a failed
// deserialization, handing over a half-filled sample as valid. Here both end as a failure that the reader on
// this thread sees (failed()) and drops, counted (Reader::malformed()).
template <class T>
class CheckedType : public TopicTraits<T>::PubSubType {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = TopicTraits<T>::PubSubType::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      ok = false;
    }
    failed() = !ok;
    return ok;
  }
  // Whether the last deserialize() on this thread failed.
  static bool& failed() {
    thread_local bool f = false;
    return f;
  }
};

}  // namespace swarm::dds
