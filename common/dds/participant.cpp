#include "common/dds/participant.hpp"

#include <fastdds/rtps/transport/UDPTransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "common/dds/agent_filter.hpp"
#include "common/dds/network.hpp"
#include "common/dds/security.hpp"
#include "common/dds/shm_ports.hpp"
#include "idl/agentTypeObject.h"
#include "idl/commonTypeObject.h"
#include "idl/worldTypeObject.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

namespace swarm::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

// The participant talks over shared memory: Fast DDS's built-in transports (UDP and SHM) or a SHM user one.
bool usesSharedMemory(const fdds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) return true;
  }
  return false;
}

// How many participant ids peers look for per host (the UDP transports' initial peers range: a participant
// beyond it is not found through initial peers); Fast DDS's 120 ids per domain without initial peers.
int participantIdRange(const fdds::DomainParticipantQos& qos) {
  int range = 120;
  if (qos.wire_protocol().builtin.initialPeersList.empty()) return range;
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPTransportDescriptor>(t)) {
      range = std::min(range, static_cast<int>(t->max_initial_peers_range()));
    }
  }
  return range;
}

std::string prefixOf(const rtps::GUID_t& guid) {
  std::ostringstream out;
  out << guid.guidPrefix;
  return out.str();
}

}  // namespace

// Fast DDS calls this on its discovery threads. It keeps each writer's partitions (a reader of every agent's
// partition checks against them, Reader in reader.hpp) and the names of the participants discovered
// (presentSince()), and hands every callback to the user's listener.
class Participant::Discovery : public fdds::DomainParticipantListener {
 public:
  explicit Discovery(fdds::DomainParticipantListener* next) : next_(next) {}

  bool writerIn(const rtps::GUID_t& writer, const std::string& partition) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = partitions_.find(writer);
    return it != partitions_.end() && std::find(it->second.begin(), it->second.end(), partition) != it->second.end();
  }

  void on_publisher_discovery(fdds::DomainParticipant* p, rtps::WriterDiscoveryInfo&& info) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
        partitions_.erase(info.info.guid());
      } else {
        std::vector<std::string>& names = partitions_[info.info.guid()];
        names.clear();
        for (auto it = info.info.m_qos.m_partition.begin(); it != info.info.m_qos.m_partition.end(); ++it) {
          names.emplace_back(it->name());
        }
      }
    }
    if (next_ != nullptr) next_->on_publisher_discovery(p, std::move(info));
  }

  // Discovery is logged: a peer lost to its lease is worth a warning (its endpoints are unmatched until it
  // is discovered again), the rest is for debugging.
  std::optional<std::chrono::steady_clock::time_point> presentSince(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::optional<std::chrono::steady_clock::time_point> since;
    for (const auto& [guid, peer] : peers_) {
      if (peer.name == name && (!since || peer.discovered > *since)) since = peer.discovered;
    }
    return since;
  }

  std::vector<rtps::GuidPrefix_t> processesNamed(const std::string& name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<rtps::GuidPrefix_t> out;
    for (const auto& [guid, peer] : peers_) {
      if (peer.name == name) out.push_back(guid.guidPrefix);
    }
    return out;
  }

  void on_participant_discovery(fdds::DomainParticipant* p, rtps::ParticipantDiscoveryInfo&& info) override {
    const std::string name = info.info.m_participantName.to_string();
    const rtps::GUID_t guid = info.info.m_guid;
    switch (info.status) {
      case rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
        spdlog::debug("DDS: discovered participant '{}' ({})", name, prefixOf(guid));
        break;
      case rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
        spdlog::warn("DDS: participant '{}' ({}) dropped: nothing from it within its lease", name, prefixOf(guid));
        break;
      case rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
        spdlog::debug("DDS: participant '{}' ({}) left", name, prefixOf(guid));
        break;
      default:
        break;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT ||
          info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT) {
        peers_.erase(guid);
      } else if (peers_.count(guid) == 0) {
        peers_[guid] = {name, std::chrono::steady_clock::now()};
      }
    }
    if (next_ != nullptr) next_->on_participant_discovery(p, std::move(info));
  }
  void onParticipantAuthentication(fdds::DomainParticipant* p, rtps::ParticipantAuthenticationInfo&& info) override {
    std::string name;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (const auto it = peers_.find(info.guid); it != peers_.end()) name = it->second.name;
    }
    if (info.status == rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT) {
      spdlog::debug("DDS: participant '{}' ({}) authenticated", name, prefixOf(info.guid));
    } else {
      spdlog::warn("DDS: participant '{}' ({}) failed authentication", name, prefixOf(info.guid));
    }
    if (next_ != nullptr) next_->onParticipantAuthentication(p, std::move(info));
  }
  void on_subscriber_discovery(fdds::DomainParticipant* p, rtps::ReaderDiscoveryInfo&& info) override {
    if (next_ != nullptr) next_->on_subscriber_discovery(p, std::move(info));
  }
  void on_type_discovery(fdds::DomainParticipant* p, const rtps::SampleIdentity& request,
                         const eprosima::fastrtps::string_255& topic,
                         const eprosima::fastrtps::types::TypeIdentifier* id,
                         const eprosima::fastrtps::types::TypeObject* object,
                         eprosima::fastrtps::types::DynamicType_ptr type) override {
    if (next_ != nullptr) next_->on_type_discovery(p, request, topic, id, object, std::move(type));
  }
  void on_type_dependencies_reply(fdds::DomainParticipant* p, const rtps::SampleIdentity& request,
                                  const eprosima::fastrtps::types::TypeIdentifierWithSizeSeq& dependencies) override {
    if (next_ != nullptr) next_->on_type_dependencies_reply(p, request, dependencies);
  }
  void on_type_information_received(fdds::DomainParticipant* p, const eprosima::fastrtps::string_255 topic,
                                    const eprosima::fastrtps::string_255 type,
                                    const eprosima::fastrtps::types::TypeInformation& information) override {
    if (next_ != nullptr) next_->on_type_information_received(p, topic, type, information);
  }

 private:
  fdds::DomainParticipantListener* const next_;
  mutable std::mutex mutex_;
  std::map<rtps::GUID_t, std::vector<std::string>> partitions_;  // by writer, while it is known
  struct Peer {
    std::string name;
    std::chrono::steady_clock::time_point discovered;
  };
  std::map<rtps::GUID_t, Peer> peers_;  // remote participants, while discovered
};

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
    throw std::invalid_argument("QoS profile file '" + path +
                                "' could not be loaded (not a valid Fast DDS XML profile file)");
  }
  loaded.insert(path);
}

void checkParticipantProfile(const DdsOptions& options) {
  loadQosFile(options.qos_file);
  fdds::DomainParticipantQos qos;
  if (fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(options.profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::invalid_argument("--qos-profile " + options.profile +
                                ": no participant profile of that name in QoS file '" + options.qos_file + "'");
  }
}

Participant::Participant(const DdsOptions& options, const std::string& name, fdds::DomainParticipantListener* listener)
    : options_(options),
      discovery_(std::make_unique<Discovery>(listener)),
      filter_factory_(std::make_unique<AgentFilterFactory>()) {
  loadQosFile(options_.qos_file);
  // Type objects let tools (the spy, Wireshark, other vendors) learn the types.
  static std::once_flag types_once;
  std::call_once(types_once, [] {
    registercommonTypes();
    registerworldTypes();
    registeragentTypes();
  });
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(options_.profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::invalid_argument("no participant profile '" + options_.profile + "' in QoS file '" + options_.qos_file +
                                "'");
  }
  qos.name(name);
  // Who we are, for tools (the spy): sent with the participant's discovery data.
  char host[256] = "";
  gethostname(host, sizeof host - 1);
  qos.properties().properties().emplace_back(kHostProperty, host, true);
  qos.properties().properties().emplace_back(kPidProperty, std::to_string(getpid()), true);
  applyNetwork(options_, qos);
  if (options_.secure()) {
    if (options_.identity.empty()) throw std::invalid_argument("--secure: this process has no identity in the swarm");
    if (!options_.discovery_server.empty() || options_.serve_discovery_port > 0) {
      throw std::invalid_argument(
          "--secure with a discovery server: Fast DDS 2.9's discovery server has no DDS Security (it came in 2.10); "
          "use multicast discovery (--interface) or --peers");
    }
    const Credentials credentials = credentialsIn(options_.security_dir, options_.identity);
    checkCredentials(credentials);
    applySecurity(credentials, qos);
  }
  if (usesSharedMemory(qos)) {
    // Never a port a killed process listened on (common/dds/shm_ports.hpp, unusedParticipantId).
    if (const auto id = unusedParticipantId(options_.domain, participantIdRange(qos))) {
      qos.wire_protocol().participant_id = *id;
    }
  }
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options_.domain), qos, discovery_.get(),
                                             fdds::StatusMask::none());
  if (participant_ == nullptr) {
    throw DdsError("could not create a DDS participant on domain " + std::to_string(options_.domain) +
                   " with profile '" + options_.profile + "'" +
                   (options_.secure() ? " and the credentials of '" + options_.identity + "' in " +
                                            options_.security_dir + " (see Fast DDS's security errors above)"
                                      : std::string()));
  }
  try {
    if (participant_->register_content_filter_factory(kAgentFilterClass, filter_factory_.get()) !=
        ReturnCode_t::RETCODE_OK) {
      throw DdsError("could not register the agent id filter");
    }
    publisher("");
    subscriber("");
  } catch (const DdsError&) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    participant_ = nullptr;
    throw;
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

Participant::FilteredTopic Participant::agentFiltered(fdds::Topic* topic, double min_interval_s) {
  if (options_.agent_ids.empty() && min_interval_s <= 0.0) return {};
  FilteredTopic filtered;
  filtered.refused = std::make_shared<RefusedIds>();
  const std::string expression = filter_factory_->expressionFor(options_.agent_ids, filtered.refused, min_interval_s);
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string name = topic->get_name() + "|agents-" + std::to_string(++filtered_);
  filtered.topic = participant_->create_contentfilteredtopic(name, topic, expression, {}, kAgentFilterClass);
  if (filtered.topic == nullptr) throw DdsError("could not create the agent id filter on " + topic->get_name());
  return filtered;
}

std::optional<std::chrono::steady_clock::time_point> Participant::presentSince(const std::string& name) const {
  return discovery_->presentSince(name);
}

std::vector<rtps::GuidPrefix_t> Participant::processesNamed(const std::string& name) const {
  return discovery_->processesNamed(name);
}

bool Participant::writerIn(const rtps::GUID_t& writer, const std::string& partition) const {
  return discovery_->writerIn(writer, partition);
}

void Participant::deleteFiltered(const FilteredTopic& filtered) {
  if (filtered.topic != nullptr) participant_->delete_contentfilteredtopic(filtered.topic);
}

fdds::Publisher* Participant::publisher(const std::string& partition) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = publishers_.find(partition); it != publishers_.end()) return it->second;
  fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
  if (!partition.empty()) qos.partition().push_back(partition.c_str());
  fdds::Publisher* p = participant_->create_publisher(qos);
  if (p == nullptr) throw DdsError("could not create a publisher in partition '" + partition + "'");
  publishers_[partition] = p;
  return p;
}

fdds::Subscriber* Participant::subscriber(const std::string& partition) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = subscribers_.find(partition); it != subscribers_.end()) return it->second;
  fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!partition.empty()) qos.partition().push_back(partition.c_str());
  fdds::Subscriber* s = participant_->create_subscriber(qos);
  if (s == nullptr) throw DdsError("could not create a subscriber in partition '" + partition + "'");
  subscribers_[partition] = s;
  return s;
}

std::string agentPartition(std::uint32_t agent_id) { return "agent-" + std::to_string(agent_id); }

}  // namespace swarm::dds
