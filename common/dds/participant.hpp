#pragma once
// RAII owner of one DomainParticipant with its publisher and subscriber. QoS comes only from the XML
// profile file: the file is loaded before any QoS is asked for, the participant is created from a named
// profile, and writers/readers from profiles named after their topics (see deploy/qos/skyswarm_qos.xml).

#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "common/dds/options.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DomainParticipantListener;
class Publisher;
class Subscriber;
class Topic;
class ContentFilteredTopic;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace swarm::dds {

// Participant properties every skyswarm process announces in discovery (propagated), for tools.
inline constexpr const char* kHostProperty = "skyswarm.host";  // the host name
inline constexpr const char* kPidProperty = "skyswarm.pid";    // the process id

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Participant {
 public:
  // `name` shows up in discovery (and in tools like the spy): e.g. "swarm-agent-3". `listener` (optional,
  // not owned, must outlive the participant) hears discovery from the first moment on.
  Participant(const DdsOptions& options, const std::string& name,
              eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const DdsOptions& options() const { return options_; }
  eprosima::fastdds::dds::DomainParticipant* raw() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }

  // The topic `topic_name` with the given type, registering the type on first use. `make_type` creates the
  // type support (called only the first time the type is seen).
  eprosima::fastdds::dds::Topic* topic(const std::string& topic_name, const std::string& type_name,
                                       eprosima::fastdds::dds::TopicDataType* (*make_type)());

  // A view of `topic` with only the samples whose agent_id equals `parameter` (common/dds/agent_filter.hpp);
  // `expression` documents the filter for tools ("agent_id = %0").
  eprosima::fastdds::dds::ContentFilteredTopic* filteredTopic(eprosima::fastdds::dds::Topic* topic,
                                                              const std::string& expression,
                                                              const std::string& parameter);

 private:
  DdsOptions options_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  int filtered_count_ = 0;
};

// Loads the QoS profile file into Fast DDS (once per file and process). Participant's constructor calls it;
// exposed so that a tool can check a file without creating a participant. Throws DdsError.
void loadQosFile(const std::string& path);
// Loads the options' QoS file and checks that it has their participant profile; throws DdsError naming both.
void checkParticipantProfile(const DdsOptions& options);

}  // namespace swarm::dds
