#pragma once
// A content filter that keeps samples whose first member, agent_id, equals the parameter. It reads the id
// straight from the serialized payload, so the writer can filter 100 kB scans per reader at no cost; the
// built-in SQL filter of Fast DDS 2.9 deserializes every sample into DynamicData first (measured: about
// 20 ms per scan with exceptions thrown per element), which is far too slow for swarm/lidar.
// Every skyswarm type starts with `@key unsigned long agent_id` (idl/common.idl), which this relies on.

#include <fastdds/dds/topic/IContentFilterFactory.hpp>

namespace swarm::dds {

constexpr const char* kAgentFilterClass = "SKYSWARM_AGENT_ID";

// Fast DDS's filter interfaces have no virtual destructor; the classes are final and deleted as themselves.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class AgentIdFilterFactory final : public eprosima::fastdds::dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char* filter_class_name, const char* type_name,
                                     const eprosima::fastdds::dds::TopicDataType* data_type,
                                     const char* filter_expression, const ParameterSeq& filter_parameters,
                                     eprosima::fastdds::dds::IContentFilter*& filter_instance) override;
  ReturnCode_t delete_content_filter(const char* filter_class_name,
                                     eprosima::fastdds::dds::IContentFilter* filter_instance) override;

  // The agent_id at the start of a serialized payload, if the encapsulation is one this understands.
  static bool agentIdOf(const unsigned char* data, unsigned length, unsigned& id);
};
#pragma GCC diagnostic pop

}  // namespace swarm::dds
