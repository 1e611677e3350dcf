#pragma once
// RAII owner of one DomainParticipant with its publisher and subscriber. QoS comes only from the XML
// profile file: the file is loaded before any QoS is asked for, the participant is created from a named
// profile, and writers/readers from profiles named after their topics (see deploy/qos/skyswarm_qos.xml).

#include <fastdds/rtps/common/Guid.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/dds/options.hpp"
#include "common/dds/security.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DomainParticipantListener;
class Publisher;
class Subscriber;
class ContentFilteredTopic;
class Topic;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace swarm::dds {

class AgentFilterFactory;
class RefusedIds;

// Participant properties every skyswarm process announces in discovery (propagated), for tools.
inline constexpr const char* kHostProperty = "skyswarm.host";  // the host name
inline constexpr const char* kPidProperty = "skyswarm.pid";    // the process id

// Partitions. Everything about one vehicle travels in its agent's partition, agentPartition(K) = "agent-K"
// (TopicTraits<T>::kPerAgent): the world's ground truth and scans for agent K, so that over the wire each
// agent receives only its own, and everything agent K writes, so that the partition a sample arrives in
// names its writer (a reader drops a sample there under another id; with DDS Security only agent K's
// credentials may write there). Tools that watch every vehicle read in kEveryPartition (it matches every
// agent's partition, but not the default partition of the world's clock and collisions); a process that knows
// the scenario reads every agent's data in kAgentPartitions and learns each writer's partition from discovery
// (Participant::writerIn).
std::string agentPartition(std::uint32_t agent_id);
inline constexpr const char* kEveryPartition = "*";
inline constexpr const char* kAgentPartitions = "agent-*";

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Participant {
 public:
  // `name` shows up in discovery (and in tools like the spy): e.g. "swarm-agent-3". `listener` (optional,
  // not owned, must outlive the participant) hears discovery from the first moment on (after the participant
  // has recorded what writerIn() needs).
  Participant(const DdsOptions& options, const std::string& name,
              eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const DdsOptions& options() const { return options_; }
  eprosima::fastdds::dds::DomainParticipant* raw() const { return participant_; }
  // The publisher / subscriber of `partition` ("" = the default partition), made on first use.
  eprosima::fastdds::dds::Publisher* publisher(const std::string& partition = "");
  eprosima::fastdds::dds::Subscriber* subscriber(const std::string& partition = "");

  // The topic `topic_name` with the given type, registering the type on first use. `make_type` creates the
  // type support (called only the first time the type is seen).
  eprosima::fastdds::dds::Topic* topic(const std::string& topic_name, const std::string& type_name,
                                       eprosima::fastdds::dds::TopicDataType* (*make_type)());

  // A view of `topic` that lets only the scenario's agent ids (and 0) through, for one reader, with the
  // counts of what it refused (common/dds/agent_filter.hpp); {nullptr, nullptr} when options().agent_ids is
  // empty (a tool reads every id). Delete it with deleteFiltered() after its reader.
  struct FilteredTopic {
    eprosima::fastdds::dds::ContentFilteredTopic* topic = nullptr;
    std::shared_ptr<RefusedIds> refused;
  };
  FilteredTopic agentFiltered(eprosima::fastdds::dds::Topic* topic, double min_interval_s = 0.0);
  void deleteFiltered(const FilteredTopic& filtered);

  // Whether discovery announced `writer` (remote or in this process) in `partition`, by the exact name. Fast
  // DDS reports a writer before it matches it with any reader, so every sample a reader receives comes from a
  // writer this knows, until the writer is removed.
  bool writerIn(const eprosima::fastrtps::rtps::GUID_t& writer, const std::string& partition) const;

  // Since when a remote participant of that name (e.g. "swarm-world") is discovered (the newest, when there
  // are several): its announcements arrive, whether or not (with DDS Security) it is authenticated yet.
  // Nothing while none is.
  std::optional<std::chrono::steady_clock::time_point> presentSince(const std::string& name) const;
  // The remote participants of that name discovered now (their GUID prefixes: several while a restarted
  // process's predecessor is still within its lease), for Reader / Writer::matchedWith().
  std::vector<eprosima::fastrtps::rtps::GuidPrefix_t> processesNamed(const std::string& name) const;

 private:
  class Discovery;  // the participant's listener: records writers' partitions and peers, passes everything on

  DdsOptions options_;
  std::unique_ptr<Discovery> discovery_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Publisher*> publishers_;    // by partition
  std::map<std::string, eprosima::fastdds::dds::Subscriber*> subscribers_;  // by partition
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::unique_ptr<AgentFilterFactory> filter_factory_;  // registered with the participant
  int filtered_ = 0;                                    // views made so far (their names are numbered)
};

// Loads the QoS profile file into Fast DDS (once per file and process). Participant's constructor calls it;
// exposed so that a tool can check a file without creating a participant. Throws DdsError.
void loadQosFile(const std::string& path);
// Loads the options' QoS file and checks that it has their participant profile; throws DdsError naming both.
void checkParticipantProfile(const DdsOptions& options);

}  // namespace swarm::dds
