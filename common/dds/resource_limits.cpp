#include "common/dds/resource_limits.hpp"

#include <fastdds/dds/core/policy/QosPolicies.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <algorithm>

#include "common/dds/options.hpp"
#include "common/types/wire_limits.hpp"

namespace swarm::dds {

namespace {
constexpr std::int32_t kRepairWindow = 256;  // samples
}  // namespace

void sizeForInstances(eprosima::fastdds::dds::ResourceLimitsQosPolicy& limits, int instances) {
  const std::int32_t per_instance = std::max(limits.max_samples_per_instance, 1);
  limits.max_instances = instances;
  // Beyond the histories, room for what a reliable reader holds, or keeps free, while it waits for lost samples
  // to be repaired (Fast DDS counts the missing ones against max_samples). Without it, every run of the 30 %
  // loss test failed: after a gap, a keep-last-1 history of 3 instances refused what came next.
  limits.max_samples = instances * per_instance + kRepairWindow;
  // Every type is bounded, so its buffers are preallocated at its largest size (a scan: half a megabyte) and
  // shared by the process's endpoints of a topic. Make one up front; more are made as samples arrive, up to
  // max_samples, and kept. (Fast DDS's default of 100 up front made 50 MB for one lidar writer.)
  limits.allocated_samples = 1;
}

int instancesFor(const DdsOptions& options) {
  return static_cast<int>(options.agent_ids.empty() ? wire::kMaxAgents : options.agent_ids.size() + 1);
}

void sizeReader(eprosima::fastdds::dds::DataReaderQos& qos, const DdsOptions& options) {
  sizeForInstances(qos.resource_limits(), instancesFor(options));
}

void sizeWriter(eprosima::fastdds::dds::DataWriterQos& qos, const DdsOptions& options) {
  sizeForInstances(qos.resource_limits(), instancesFor(options));
  qos.writer_resource_limits().reader_filters_allocation = eprosima::fastrtps::ResourceLimitedContainerConfig(0, 0, 0);
}

}  // namespace swarm::dds
