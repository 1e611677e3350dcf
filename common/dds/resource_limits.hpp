#pragma once
// The resource limits of every reader and writer, sized from the scenario. The XML profiles give the history
// per instance and the memory policy; the instance count comes from the scenario's agents, which only the
// process knows, so these limits (and the writers' filtering, below) are the only QoS the code sets.

namespace eprosima::fastdds::dds {
class DataReaderQos;
class DataWriterQos;
class ResourceLimitsQosPolicy;
}  // namespace eprosima::fastdds::dds

namespace swarm::dds {

struct DdsOptions;

// Sets `limits` for `instances` instances, keeping the profile's samples per instance, with room for 256
// samples more (waiting for repairs) and one sample's buffer allocated up front.
void sizeForInstances(eprosima::fastdds::dds::ResourceLimitsQosPolicy& limits, int instances);
// The scenario's agents and the world (options.agent_ids + 1), or wire::kMaxAgents for a tool.
int instancesFor(const DdsOptions& options);

// A reader's and a writer's QoS for a process with these options. A writer does not filter samples for
// readers: each reader's agent id filter counts what it refuses (common/dds/agent_filter.hpp).
void sizeReader(eprosima::fastdds::dds::DataReaderQos& qos, const DdsOptions& options);
void sizeWriter(eprosima::fastdds::dds::DataWriterQos& qos, const DdsOptions& options);

}  // namespace swarm::dds
