#pragma once
// A process that knows its scenario reads samples of the scenario's agent ids, and of 0 (the world), only.
// Every such reader reads through a content filter that looks at the first bytes of each sample as it
// arrives, before the middleware stores it (Fast DDS runs a reader's filter after its size check and before
// the sample takes a slot of the history). Without it, a writer of unknown ids, forged or a tool's, holds one
// instance of the history per id for as long as it lives, and with the instances sized from the scenario
// (common/dds/resource_limits.hpp) a handful of them would lock the real agents out. Refused samples are
// counted by id (Reader::unknownIds()). Writers do not filter for readers, so every count is the reader's.
// The same filter decimates for a watcher that asks for it (ReaderOptions::min_interval_s): at most one sample
// per agent per interval of header.stamp passes, read from the same first bytes, so that a sample the watcher
// would throw away is never decoded nor stored (a 16-vehicle swarm's scans are 160 of ~60 kB a second).

#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace swarm::dds {

inline constexpr const char* kAgentFilterClass = "SKYSWARM_AGENT_IDS";

// Samples one reader's filter refused, by agent id. Thread-safe.
class RefusedIds {
 public:
  void add(std::uint32_t id);
  std::map<std::uint32_t, std::uint64_t> counts() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::uint32_t, std::uint64_t> counts_;
};

// Fast DDS 2.9's filter interfaces have no virtual destructor: the factory deletes only filters it made, as
// what they are, and the participant owns the factory.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
// The filter class every participant registers. A filter's expression is "<nonce>-<reader> <interval> <id> ...":
// this factory's random number and the number under which expressionFor() keeps the reader's counts (another
// participant's factory declines it: no writer filters for a reader), the least interval of header.stamp
// between two samples of one agent (0: every sample), and the ids it lets through (none listed: every id).
class AgentFilterFactory final : public eprosima::fastdds::dds::IContentFilterFactory {
 public:
  // The expression for a new reader of `ids` (0 is added, unless `ids` is empty: then every id passes), whose
  // refusals go to `refused`, and that takes one sample per agent per `min_interval_s` of header.stamp.
  std::string expressionFor(const std::vector<std::uint32_t>& ids, std::shared_ptr<RefusedIds> refused,
                            double min_interval_s = 0.0);

  ReturnCode_t create_content_filter(const char* filter_class_name, const char* type_name,
                                     const eprosima::fastdds::dds::TopicDataType* data_type,
                                     const char* filter_expression, const ParameterSeq& filter_parameters,
                                     eprosima::fastdds::dds::IContentFilter*& filter_instance) override;
  ReturnCode_t delete_content_filter(const char* filter_class_name,
                                     eprosima::fastdds::dds::IContentFilter* filter_instance) override;

 private:
  std::mutex mutex_;
  const std::uint64_t nonce_ = std::random_device{}() | std::uint64_t{std::random_device{}()} << 32;  // this factory's
  std::uint64_t next_ = 0;
  std::map<std::uint64_t, std::shared_ptr<RefusedIds>> refused_;  // by reader number
};
#pragma GCC diagnostic pop

// The agent id a serialized swarm sample starts with (every swarm type's first member, after the CDR
// encapsulation header), if the bytes are plain CDR and long enough.
std::optional<std::uint32_t> serializedAgentId(const unsigned char* data, std::size_t length);
// Its header.stamp (every swarm type's second member, a Header, whose first member is the stamp), likewise.
std::optional<double> serializedStamp(const unsigned char* data, std::size_t length);

}  // namespace swarm::dds
