#include "spy/spy_node.hpp"

#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "common/dds/participant.hpp"
#include "common/dds/reader.hpp"
#include "common/dds/topics.hpp"
#include "common/dds/writer.hpp"
#include "spy/idl_json.hpp"

namespace swarm::spy {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

template <class T>
std::string text(const T& v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string seconds(const eprosima::fastrtps::Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return "infinite";
  std::ostringstream s;
  s << d.to_ns() * 1e-9 << " s";
  return s.str();
}

const char* reliabilityName(fdds::ReliabilityQosPolicyKind k) {
  return k == fdds::RELIABLE_RELIABILITY_QOS ? "reliable" : "best effort";
}

const char* durabilityName(fdds::DurabilityQosPolicyKind k) {
  switch (k) {
    case fdds::VOLATILE_DURABILITY_QOS:
      return "volatile";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS:
      return "transient local";
    case fdds::TRANSIENT_DURABILITY_QOS:
      return "transient";
    case fdds::PERSISTENT_DURABILITY_QOS:
      return "persistent";
  }
  return "?";
}

std::string livelinessText(const fdds::LivelinessQosPolicy& l) {
  const char* kind = l.kind == fdds::AUTOMATIC_LIVELINESS_QOS               ? "automatic"
                     : l.kind == fdds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS ? "manual by participant"
                                                                            : "manual by topic";
  return std::string(kind) + ", lease " + seconds(l.lease_duration);
}

std::string partitionsText(const fdds::PartitionQosPolicy& p) {
  std::string out;
  for (const std::string& n : p.names()) out += (out.empty() ? "" : ",") + n;
  return out;
}

std::string prefixOf(const rtps::GUID_t& guid) { return text(guid.guidPrefix); }

}  // namespace

bool latched(const std::string& topic) {
  return topic == "swarm/path" || topic == "swarm/priority" || topic == "swarm/trajectory" || topic == "swarm/status" ||
         topic == "swarm/collision" || topic == "swarm/world";
}

namespace {

template <class T>
class TypedStream : public Stream {
 public:
  TypedStream(dds::Participant& participant, Wakeup* wakeup, Reading reading, Content content)
      : content_(content), reader_(participant, options(wakeup, profile(participant, reading))) {}

  void take(const std::function<void(Sample&&)>& on) override {
    for (auto& r : reader_.takeReceived()) {
      Sample out;
      out.arrival = r.arrival;
      out.source_ns = r.source_ns;
      out.stamp = r.sample.header().stamp();
      out.writer = text(r.writer);
      out.agent_id = r.sample.agent_id();
      out.cdr = dds::toCdr(r.sample);
      out.bytes = out.cdr.size();
      if (content_ == Content::kJson) {
        out.value = toJson(r.sample);
        out.cdr.clear();
      }
      on(std::move(out));
    }
  }
  std::string typeName() const override { return Traits::kTypeName; }
  bool perAgent() const override { return Traits::kPerAgent; }

 private:
  using Traits = dds::TopicTraits<T>;
  // A reliable reader matches no best-effort writer (swarm/fleet's): those are read best effort.
  static std::string profile(dds::Participant& participant, Reading reading) {
    if (reading == Reading::kLive) return "spy";
    if (latched(Traits::kTopic)) return "spy-latched";
    fdds::DataWriterQos writers;
    const bool reliable =
        participant.publisher()->get_datawriter_qos_from_profile(Traits::kTopic, writers) == ReturnCode_t::RETCODE_OK &&
        writers.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS;
    return reading == Reading::kEvery && reliable ? "spy-every" : "spy";
  }
  static dds::ReaderOptions options(Wakeup* wakeup, const std::string& profile) {
    dds::ReaderOptions o;
    o.queue_capacity = 1 << 16;
    o.wakeup = wakeup;
    o.profile = profile;
    // A vehicle's data is read in every agent's partition (kEveryPartition: the spy knows no scenario).
    return o;
  }
  Content content_;
  dds::Reader<T> reader_;
};

}  // namespace

// Every type of the swarm, one topic each, in the order tools list them.
template <class... Types>
struct SwarmTypes {
  static std::vector<std::string> topics() { return {dds::TopicTraits<Types>::kTopic...}; }
  // A stream of the type whose topic is `topic`; nullptr for no such topic.
  template <class... Args>
  static std::unique_ptr<Stream> open(const std::string& topic, Args&&... args);
};
using AllTypes = SwarmTypes<Clock, GroundTruth, LidarScan, ControlCommand, CollisionEvent, Pose, Path, Priority,
                            Trajectory, Status, WorldDescription, FleetTruth>;

const std::vector<std::string>& swarmTopics() {
  static const std::vector<std::string> topics = AllTypes::topics();
  return topics;
}

bool isSwarmTopic(const std::string& topic) {
  const auto& all = swarmTopics();
  return std::find(all.begin(), all.end(), topic) != all.end();
}

// Discovery, as Fast DDS reports it on its own threads: kept under a lock, read by the tool's loop.
class Spy::Listener : public fdds::DomainParticipantListener {
 public:
  explicit Listener(Wakeup& wakeup) : wakeup_(wakeup) {}

  void on_participant_discovery(fdds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string key = text(info.info.m_guid.guidPrefix);
    ParticipantInfo& p = participants_[key];
    p.guid = key;
    if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
        info.status == rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
      p.name = info.info.m_participantName.to_string();
      p.lease_s = static_cast<double>(info.info.m_leaseDuration.to_ns()) * 1e-9;
      p.liveness = Liveness::kAlive;
      for (auto it = info.info.m_properties.begin(); it != info.info.m_properties.end(); ++it) {
        if (it->first() == dds::kHostProperty) p.host = it->second();
        if (it->first() == dds::kPidProperty) p.pid = std::atol(it->second().c_str());
      }
    } else if (info.status == rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT) {
      p.liveness = Liveness::kLost;  // its lease expired
    } else if (info.status == rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT) {
      p.liveness = Liveness::kLeft;
    }
    wakeup_.notify();
  }

  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    update(endpointOf(info.info, true), prefixOf(info.info.guid()),
           info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
  }

  void on_subscriber_discovery(fdds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    update(endpointOf(info.info, false), prefixOf(info.info.guid()),
           info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
  }

  // A writer's or reader's discovery data (WriterProxyData and ReaderProxyData share these members).
  template <class ProxyData>
  static EndpointInfo endpointOf(const ProxyData& d, bool writer) {
    EndpointInfo e;
    e.writer = writer;
    e.guid = text(d.guid());
    e.topic = d.topicName().to_string();
    e.type = d.typeName().to_string();
    const auto& q = d.m_qos;
    e.reliability = reliabilityName(q.m_reliability.kind);
    e.durability = durabilityName(q.m_durability.kind);
    e.deadline = seconds(q.m_deadline.period);
    e.liveliness = livelinessText(q.m_liveliness);
    e.partitions = partitionsText(q.m_partition);
    e.ownership = q.m_ownership.kind == fdds::EXCLUSIVE_OWNERSHIP_QOS ? "exclusive" : "shared";
    for (const auto& l : d.remote_locators().unicast) e.locators.push_back(text(l));
    return e;
  }

  std::vector<ParticipantInfo> participants() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<ParticipantInfo> out;
    for (const auto& [key, p] : participants_) out.push_back(p);
    return out;
  }

  std::vector<EndpointInfo> endpoints() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<EndpointInfo> out;
    for (const auto& [guid, e] : endpoints_) {
      EndpointInfo copy = e.info;
      const auto p = participants_.find(e.participant);
      copy.participant = p != participants_.end() && !p->second.name.empty() ? p->second.name : e.participant;
      out.push_back(std::move(copy));
    }
    return out;
  }

 private:
  struct Known {
    EndpointInfo info;
    std::string participant;  // GUID prefix
  };
  void update(EndpointInfo&& e, const std::string& participant, bool removed) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (removed) {
      endpoints_.erase(e.guid);
    } else {
      const std::string guid = e.guid;
      endpoints_[guid] = {std::move(e), participant};
    }
    wakeup_.notify();
  }

  Wakeup& wakeup_;
  mutable std::mutex mutex_;
  std::map<std::string, ParticipantInfo> participants_;
  std::map<std::string, Known> endpoints_;
};

Spy::Spy(const dds::DdsOptions& options)
    : options_(options),
      listener_(std::make_unique<Listener>(wakeup_)),
      participant_(std::make_unique<dds::Participant>(options.as(dds::kSpyIdentity), "swarm-spy", listener_.get())) {}

Spy::~Spy() {
  participant_.reset();  // before the listener it reports to
}

std::vector<ParticipantInfo> Spy::participants() const { return listener_->participants(); }

std::vector<EndpointInfo> Spy::endpoints() const {
  std::vector<EndpointInfo> out;
  const std::string own = text(participant_->raw()->guid().guidPrefix);
  for (EndpointInfo& e : listener_->endpoints()) {
    if (e.guid.rfind(own, 0) != 0) out.push_back(std::move(e));  // not the spy's own readers
  }
  // History is local QoS (not announced): for the swarm's own processes it is their topic's profile.
  for (EndpointInfo& e : out) {
    const bool ours = roleOf(e.participant) != "unknown";
    std::string profile = e.topic;
    if (roleOf(e.participant) == "spy" || roleOf(e.participant) == "view")
      profile = latched(e.topic) ? "spy-latched" : "spy";
    std::string history = "not announced in discovery";
    if (ours) {
      if (e.writer) {
        fdds::DataWriterQos q;
        if (participant_->publisher()->get_datawriter_qos_from_profile(profile, q) == ReturnCode_t::RETCODE_OK) {
          history = q.history().kind == fdds::KEEP_ALL_HISTORY_QOS ? "keep all"
                                                                   : "keep last " + std::to_string(q.history().depth);
        }
      } else {
        fdds::DataReaderQos q;
        if (participant_->subscriber()->get_datareader_qos_from_profile(profile, q) == ReturnCode_t::RETCODE_OK) {
          history = q.history().kind == fdds::KEEP_ALL_HISTORY_QOS ? "keep all"
                                                                   : "keep last " + std::to_string(q.history().depth);
        }
      }
      history += " (QoS profile '" + profile + "')";
    }
    e.history = history;
  }
  return out;
}

template <class... Types>
template <class... Args>
std::unique_ptr<Stream> SwarmTypes<Types...>::open(const std::string& topic, Args&&... args) {
  std::unique_ptr<Stream> stream;
  ((stream == nullptr && topic == dds::TopicTraits<Types>::kTopic
        ? void(stream = std::make_unique<TypedStream<Types>>(std::forward<Args>(args)...))
        : void()),
   ...);
  return stream;
}

namespace {

// The writers of one type, by agent id, made as samples need them.
class TypedWriters {
 public:
  virtual ~TypedWriters() = default;
  virtual void prepare(dds::Participant& participant, std::uint32_t agent_id) = 0;
  virtual bool write(dds::Participant& participant, const std::vector<std::uint8_t>& cdr) = 0;
};

template <class T>
class TypedWritersOf final : public TypedWriters {
 public:
  bool write(dds::Participant& participant, const std::vector<std::uint8_t>& cdr) override {
    T sample;
    if (!dds::fromCdr(cdr, sample)) return false;
    return writer(participant, sample.agent_id()).write(sample);
  }
  void prepare(dds::Participant& participant, std::uint32_t agent_id) override { writer(participant, agent_id); }

 private:
  dds::Writer<T>& writer(dds::Participant& participant, std::uint32_t id) {
    auto it = writers_.find(id);
    if (it == writers_.end()) {
      std::unique_ptr<dds::Writer<T>> w;
      if constexpr (dds::TopicTraits<T>::kPerAgent) {
        w = std::make_unique<dds::Writer<T>>(participant, id);
      } else {
        w = std::make_unique<dds::Writer<T>>(participant);
      }
      it = writers_.emplace(id, std::move(w)).first;
    }
    return *it->second;
  }
  std::map<std::uint32_t, std::unique_ptr<dds::Writer<T>>> writers_;
};

template <class... Types>
std::unique_ptr<TypedWriters> writersOf(const std::string& topic, SwarmTypes<Types...>*) {
  std::unique_ptr<TypedWriters> w;
  ((w == nullptr && topic == dds::TopicTraits<Types>::kTopic ? void(w = std::make_unique<TypedWritersOf<Types>>())
                                                             : void()),
   ...);
  return w;
}

}  // namespace

struct Publisher::Impl {
  explicit Impl(const dds::DdsOptions& options) : participant(options, "swarm-spy-play") {}
  TypedWriters& of(const std::string& topic);
  dds::Participant participant;
  std::map<std::string, std::unique_ptr<TypedWriters>> writers;  // by topic
};

Publisher::Publisher(const dds::DdsOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Publisher::~Publisher() = default;

TypedWriters& Publisher::Impl::of(const std::string& topic) {
  auto it = writers.find(topic);
  if (it == writers.end()) {
    auto w = writersOf(topic, static_cast<AllTypes*>(nullptr));
    if (!w) throw std::invalid_argument("unknown topic '" + topic + "'");
    it = writers.emplace(topic, std::move(w)).first;
  }
  return *it->second;
}

void Publisher::prepare(const std::string& topic, std::uint32_t agent_id) {
  impl_->of(topic).prepare(impl_->participant, agent_id);
}

bool Publisher::write(const std::string& topic, const std::vector<std::uint8_t>& cdr) {
  return impl_->of(topic).write(impl_->participant, cdr);
}

std::unique_ptr<Stream> Spy::open(const std::string& topic, Reading reading, Content content) {
  if (auto stream = AllTypes::open(topic, *participant_, &wakeup_, reading, content)) return stream;
  std::string known;
  for (const std::string& t : swarmTopics()) known += (known.empty() ? "" : ", ") + t;
  throw std::invalid_argument("unknown topic '" + topic + "' (the swarm's topics: " + known + ")");
}

}  // namespace swarm::spy
