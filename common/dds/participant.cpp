#include "common/dds/participant.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "common/dds/agent_filter.hpp"
#include "idl/agentTypeObject.h"
#include "idl/commonTypeObject.h"
#include "idl/worldTypeObject.h"

#include <unistd.h>

#include <cstdlib>
#include <mutex>
#include <set>

namespace swarm::dds {

namespace fdds = eprosima::fastdds::dds;

void loadQosFile(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(path)) return;
  if (loaded.empty()) {
    // Fast DDS logs to stdout by default; keep a process's stdout for its own output.
    fdds::Log::ClearConsumers();
    auto consumer = std::make_unique<fdds::StdoutErrConsumer>();
    consumer->stderr_threshold(fdds::Log::Kind::Info);
    fdds::Log::RegisterConsumer(std::move(consumer));
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Fast DDS loads FASTRTPS_DEFAULT_PROFILES_FILE by itself on load_profiles(); loading it a second time
  // would only produce "profile already exists" errors.
  const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  const bool is_env_file = env != nullptr && path == env;
  const auto rc = is_env_file ? factory->load_profiles() : factory->load_XML_profiles_file(path);
  if (rc != ReturnCode_t::RETCODE_OK) {
    throw DdsError("QoS profile file '" + path + "' could not be loaded (not a valid Fast DDS XML profile file)");
  }
  loaded.insert(path);
}

void checkParticipantProfile(const DdsOptions& options) {
  loadQosFile(options.qos_file);
  fdds::DomainParticipantQos qos;
  if (fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(options.profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("--qos-profile " + options.profile + ": no participant profile of that name in QoS file '" +
                   options.qos_file + "'");
  }
}

Participant::Participant(const DdsOptions& options, const std::string& name, fdds::DomainParticipantListener* listener)
    : options_(options) {
  loadQosFile(options_.qos_file);
  // Type objects let tools learn the types and content filters parse their expressions.
  static std::once_flag types_once;
  std::call_once(types_once, [] {
    registercommonTypes();
    registerworldTypes();
    registeragentTypes();
  });
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options_.profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("no participant profile '" + options_.profile + "' in QoS file '" + options_.qos_file + "'");
  }
  qos.name(name);
  // Who we are, for tools (the spy): sent with the participant's discovery data.
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  qos.properties().properties().emplace_back(kHostProperty, host, true);
  qos.properties().properties().emplace_back(kPidProperty, std::to_string(getpid()), true);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options_.domain), qos, listener,
                                             fdds::StatusMask::none());
  if (participant_ == nullptr) {
    throw DdsError("could not create a DDS participant on domain " + std::to_string(options_.domain) +
                   " with profile '" + options_.profile + "'");
  }
  // Registered on every participant, so that writers filter on their side (see agent_filter.hpp).
  static AgentIdFilterFactory agent_filter;
  if (participant_->register_content_filter_factory(kAgentFilterClass, &agent_filter) != ReturnCode_t::RETCODE_OK) {
    factory->delete_participant(participant_);
    throw DdsError("could not register the agent_id content filter");
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("could not create a publisher/subscriber on domain " + std::to_string(options_.domain));
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::topic(const std::string& topic_name, const std::string& type_name,
                                fdds::TopicDataType* (*make_type)()) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = topics_.find(topic_name); it != topics_.end()) return it->second;
  if (participant_->find_type(type_name).empty()) {
    fdds::TypeSupport type(make_type());
    // Keep the type object (tools learn the types from it) but do not announce type information:
    // Cyclone DDS 0.10 drops every endpoint that announces it (docs/dependencies.md).
    type->auto_fill_type_object(true);
    type->auto_fill_type_information(false);
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("could not register type " + type_name);
    }
  }
  fdds::Topic* t = participant_->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError("could not create topic " + topic_name + " (" + type_name + ")");
  topics_[topic_name] = t;
  return t;
}

fdds::ContentFilteredTopic* Participant::filteredTopic(fdds::Topic* topic, const std::string& expression,
                                                       const std::string& parameter) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string name = topic->get_name() + "/filtered" + std::to_string(++filtered_count_);
  auto* cft = participant_->create_contentfilteredtopic(name, topic, expression, {parameter}, kAgentFilterClass);
  if (cft == nullptr) {
    throw DdsError("could not create a content filter '" + expression + "' on " + topic->get_name());
  }
  return cft;
}

}  // namespace swarm::dds
