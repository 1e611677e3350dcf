#pragma once
// Typed DataReader with RAII that only hands samples over (docs/design.md: callbacks never do work). It keeps
// the latest sample per key (agent_id) and, if asked, a bounded queue of every sample in arrival order; the
// process loop reads either and can sleep on a Wakeup that the reader rings on each arrival.
// QoS: the data_reader profile named after the topic.

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/core/wakeup.hpp"
#include "common/dds/agent_filter.hpp"
#include "common/dds/matched_processes.hpp"
#include "common/dds/participant.hpp"
#include "common/dds/resource_limits.hpp"
#include "common/dds/topics.hpp"

namespace swarm::dds {

// Whose samples a reader accepts. Without DDS Security anyone on the domain can write any topic; pinning keeps
// a second process (participant) from speaking for an agent, or for the world, that already speaks. The pin is
// the first writer's participant; it holds while that participant has a writer matched, so a restarted process
// is accepted once its old writer is gone (it left, or its lease expired).
enum class WriterPin {
  kAny,        // every writer (watchers: the spy, the launcher)
  kPerKey,     // the first writer of each key owns that key (agents' topics: one process per agent id)
  kOneWriter,  // the first writer on the topic owns all of it (the world's topics: clock, ground truth, lidar)
};

// Where a reader reads (participant.hpp, "partitions"). By default a process that knows the scenario reads a
// topic of one vehicle's data in every agent's partition (kAgentPartitions), with one DataReader, and drops and
// counts a sample whose writer discovery did not announce in that sample's agent's partition (foreign()); a tool
// that knows no scenario reads in kEveryPartition. The world's other topics: the default partition.
struct ReaderOptions {
  std::size_t queue_capacity = 0;         // samples kept in arrival order; 0 = latest-per-key only
  std::optional<std::uint32_t> only_key;  // this agent's own data: read only in agentPartition(only_key)
  std::string partition;                  // read only in this partition instead ("" = the default above)
  Wakeup* wakeup = nullptr;               // rung after every received sample
  std::string topic_name;                 // default: the type's topic
  std::string profile;                    // data_reader profile; default: the one named after the topic
  WriterPin pin = WriterPin::kAny;        // samples of any other writer are dropped and counted (intruders())
  int wake_channel = 0;                   // the Wakeup channel rung (a loop can wait for one kind of input)
  // > 0: at most one sample per agent per this much of header.stamp, dropped before it is decoded or stored
  // (a watcher's decimation; agent_filter.hpp).
  double min_interval_s = 0.0;
};

template <class T>
class Reader {
 public:
  using Traits = TopicTraits<T>;

  // `pin_check` (with a pin): only a sample that passes it pins its key (or the topic) to its writer, so that
  // a process sending garbage before the real one starts does not lock it out; other samples of an unpinned key
  // pass on (to be refused by the caller's own validation).
  explicit Reader(Participant& participant, ReaderOptions options = {}, std::function<bool(const T&)> pin_check = {})
      : participant_(participant), options_(std::move(options)), pin_check_(std::move(pin_check)) {
    if (options_.topic_name.empty()) options_.topic_name = Traits::kTopic;
    auto* topic = participant.topic(options_.topic_name, Traits::kTypeName, &makeType);
    eprosima::fastdds::dds::DataReaderQos qos;
    if (participant.subscriber()->get_datareader_qos_from_profile(profile(), qos) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("no data_reader profile '" + profile() + "' in " + participant.options().qos_file);
    }
    sizeReader(qos, participant.options());
    if (options_.only_key) {
      open(topic, qos, agentPartition(*options_.only_key), options_.only_key);
    } else if (!options_.partition.empty() || !Traits::kPerAgent) {
      open(topic, qos, options_.partition, std::nullopt);
    } else if (participant.options().agent_ids.empty()) {
      open(topic, qos, kEveryPartition, std::nullopt);
    } else {
      // One reader for every agent, not one per agent's partition: discovery announces each reader to every
      // participant, and N readers per topic made discovery of 32 vehicles never finish.
      for (const std::uint32_t id : participant.options().agent_ids) partition_of_[id] = agentPartition(id);
      open(topic, qos, kAgentPartitions, std::nullopt);
    }
  }
  ~Reader() { close(); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // The newest sample received with this key, if any.
  std::optional<T> latest(std::uint32_t key) const {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = latest_.find(key);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }

  // The newest sample of every key seen so far.
  std::map<std::uint32_t, T> latestAll() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return latest_;
  }

  // A queued sample with what is known of its arrival.
  struct Received {
    T sample;
    double arrival = 0.0;      // steady clock, seconds since its epoch (for rate measurements)
    std::uint64_t owners = 0;  // how many processes had held its key in turn when it arrived (with a pin):
                               // a count higher than that of the sample before means a process took the key over
    eprosima::fastrtps::rtps::GuidPrefix_t writer;  // its writer's participant
    std::int64_t source_ns = 0;  // its DDS source timestamp: the writer's clock when it was written [ns]
  };
  // Removes and returns the queued samples, oldest first (needs queue_capacity > 0).
  std::vector<Received> takeReceived() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Received> out(std::make_move_iterator(queue_.begin()), std::make_move_iterator(queue_.end()));
    queue_.clear();
    return out;
  }
  // The same, the samples alone.
  std::vector<T> take() {
    std::vector<T> out;
    for (Received& r : takeReceived()) out.push_back(std::move(r.sample));
    return out;
  }

  std::uint64_t received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  // Samples under an agent's id whose writer is not in that agent's partition: dropped (none unless a writer
  // forges an id). By the id they claimed.
  std::map<std::uint32_t, std::uint64_t> foreign() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return foreign_;
  }
  // Whether a writer holds `key` (kPerKey; the topic with kOneWriter): then every sample of it that take()
  // hands over came from that writer's process.
  bool pinned(std::uint32_t key) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return owners_.count(options_.pin == WriterPin::kOneWriter ? 0u : key) > 0;
  }
  // Samples dropped because another writer owns their key (or the topic), by key.
  std::map<std::uint32_t, std::uint64_t> intruders() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return intruders_;
  }
  // Samples of agent ids outside the scenario, refused by the filter before they were stored, by id (none for
  // a reader of a tool, which reads every id).
  std::map<std::uint32_t, std::uint64_t> unknownIds() const {
    if (!slot_->filtered.refused) return {};
    return slot_->filtered.refused->counts();
  }
  // Samples whose bytes did not decode as T: dropped.
  std::uint64_t malformed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return malformed_;
  }
  // Samples pushed out of a full queue before the loop took them.
  std::uint64_t overflowed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return overflowed_;
  }

  int matchedWriters() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    slot_->reader->get_subscription_matched_status(status);
    return status.current_count;
  }
  // Whether a writer of that process (participant) is matched now.
  bool matchedWith(const eprosima::fastrtps::rtps::GuidPrefix_t& process) const { return matched_.has(process); }
  // Since when the newest writer now matched was matched (steady clock); nothing while none is.
  std::optional<std::chrono::steady_clock::time_point> matchedSince() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return matched_since_;
  }

  // Writers (peers) currently alive by their liveliness QoS.
  int aliveWriters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return slot_->alive_writers;
  }

  // The DataReader, for its QoS.
  eprosima::fastdds::dds::DataReader* raw() const { return slot_->reader; }

 private:
  // The DataReader in its partition with its listener; `key`: the only agent id that may be written there.
  struct Slot : eprosima::fastdds::dds::DataReaderListener {
    Slot(Reader& r, std::string p, std::optional<std::uint32_t> k) : owner(r), partition(std::move(p)), key(k) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* r) override { owner.onData(*this, r); }
    void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                 const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override {
      owner.onMatched(status);
    }
    void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
      owner.onLiveliness(*this, status);
    }
    Reader& owner;
    const std::string partition;
    const std::optional<std::uint32_t> key;
    Participant::FilteredTopic filtered;
    eprosima::fastdds::dds::DataReader* reader = nullptr;
    int alive_writers = 0;  // under owner.mutex_
  };

  static eprosima::fastdds::dds::TopicDataType* makeType() { return new CheckedType<T>(); }
  std::string profile() const { return options_.profile.empty() ? options_.topic_name : options_.profile; }

  void open(eprosima::fastdds::dds::Topic* topic, const eprosima::fastdds::dds::DataReaderQos& qos,
            const std::string& partition, std::optional<std::uint32_t> key) {
    auto slot = std::make_unique<Slot>(*this, partition, key);
    eprosima::fastdds::dds::Subscriber* subscriber = participant_.subscriber(partition);
    slot->filtered = participant_.agentFiltered(topic, options_.min_interval_s);
    eprosima::fastdds::dds::TopicDescription* source = topic;
    if (slot->filtered.topic != nullptr) source = slot->filtered.topic;
    slot->reader = subscriber->create_datareader(source, qos, slot.get());
    if (slot->reader == nullptr) {
      participant_.deleteFiltered(slot->filtered);
      throw DdsError("could not create a reader on " + options_.topic_name + " in partition '" + partition +
                     "' with the QoS of profile '" + profile() + "' in " + participant_.options().qos_file +
                     (participant_.options().secure() ? " (or this participant's permissions forbid it)" : ""));
    }
    slot_ = std::move(slot);
  }

  void close() {
    if (!slot_) return;
    slot_->reader->set_listener(nullptr);
    participant_.subscriber(slot_->partition)->delete_datareader(slot_->reader);
    participant_.deleteFiltered(slot_->filtered);
    slot_.reset();
  }

  void onData(const Slot& slot, eprosima::fastdds::dds::DataReader* reader) {
    T sample;
    eprosima::fastdds::dds::SampleInfo info;
    std::uint64_t taken = 0;
    auto& decodes = CheckedType<T>::decodes();
    const std::uint64_t failed_before = decodes.failed;
    decodes.last_failed = false;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // dispose / unregister notifications carry no data
      std::lock_guard<std::mutex> lock(mutex_);
      if (decodes.last_failed) {  // handed over although its bytes did not decode (counted below)
        decodes.last_failed = false;
        sample = T();
        continue;
      }
      if ((slot.key && Traits::key(sample) != *slot.key) || !fromItsPartition(sample, info)) {
        ++foreign_[Traits::key(sample)];
        continue;
      }
      if (!owns(sample, info.publication_handle)) {
        ++intruders_[Traits::key(sample)];
        continue;
      }
      ++received_;
      if (options_.queue_capacity > 0) {
        if (queue_.size() >= options_.queue_capacity) {
          queue_.pop_front();
          ++overflowed_;
        }
        const auto owner = pins_.find(options_.pin == WriterPin::kOneWriter ? 0u : Traits::key(sample));
        queue_.push_back({sample,
                          std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(),
                          owner == pins_.end() ? 0 : owner->second,
                          eprosima::fastrtps::rtps::iHandle2GUID(info.publication_handle).guidPrefix,
                          info.source_timestamp.to_ns()});
      }
      latest_[Traits::key(sample)] = std::move(sample);
      ++taken;
    }
    if (const std::uint64_t failed = decodes.failed - failed_before; failed > 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      malformed_ += failed;
    }
    if (taken > 0 && options_.wakeup != nullptr) options_.wakeup->notify(options_.wake_channel, taken);
  }

  // Whether the sample's writer writes in the partition of the agent the sample is about (a reader in
  // kAgentPartitions; any other reader's partition is matched by DDS).
  bool fromItsPartition(const T& sample, const eprosima::fastdds::dds::SampleInfo& info) const {
    if (partition_of_.empty()) return true;
    const auto it = partition_of_.find(Traits::key(sample));
    if (it == partition_of_.end()) return false;  // not a scenario agent (the agent filter refuses those first)
    return participant_.writerIn(eprosima::fastrtps::rtps::iHandle2GUID(info.publication_handle), it->second);
  }

  // Whether `writer` may speak for `key`; the first writer to do so is pinned (caller holds mutex_).
  bool owns(const T& sample, const eprosima::fastrtps::rtps::InstanceHandle_t& writer) {
    if (options_.pin == WriterPin::kAny) return true;
    const std::uint32_t slot = options_.pin == WriterPin::kOneWriter ? 0u : Traits::key(sample);
    const auto process = eprosima::fastrtps::rtps::iHandle2GUID(writer).guidPrefix;
    const auto it = owners_.find(slot);
    if (it == owners_.end()) {
      if (!pin_check_ || pin_check_(sample)) {
        owners_.emplace(slot, process);
        ++pins_[slot];
      }
      return true;
    }
    return it->second == process;
  }

  // A writer that is gone (unmatched: it left, or its lease expired) gives up what it owned.
  void onMatched(const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) {
    matched_.changed(status.last_publication_handle, status.current_count_change);
    std::lock_guard<std::mutex> lock(mutex_);
    if (status.current_count == 0) {
      matched_since_.reset();
    } else if (status.current_count_change > 0) {
      matched_since_ = std::chrono::steady_clock::now();
    }
    if (status.current_count_change >= 0) return;
    const auto gone = eprosima::fastrtps::rtps::iHandle2GUID(status.last_publication_handle).guidPrefix;
    for (auto it = owners_.begin(); it != owners_.end();) {
      it = it->second == gone ? owners_.erase(it) : std::next(it);
    }
  }

  void onLiveliness(Slot& slot, const eprosima::fastdds::dds::LivelinessChangedStatus& status) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      slot.alive_writers = status.alive_count;
    }
    if (options_.wakeup != nullptr) options_.wakeup->notify(options_.wake_channel, 1);
  }

  Participant& participant_;
  ReaderOptions options_;
  const std::function<bool(const T&)> pin_check_;
  mutable std::mutex mutex_;
  std::unique_ptr<Slot> slot_;                         // made by the constructor
  std::map<std::uint32_t, std::string> partition_of_;  // a reader in kAgentPartitions: each scenario id's partition
  std::map<std::uint32_t, T> latest_;
  std::deque<Received> queue_;
  std::uint64_t received_ = 0;
  std::uint64_t overflowed_ = 0;
  std::map<std::uint32_t, std::uint64_t> foreign_;
  std::uint64_t malformed_ = 0;
  std::map<std::uint32_t, eprosima::fastrtps::rtps::GuidPrefix_t> owners_;  // pinned participant by key (0: topic)
  std::map<std::uint32_t, std::uint64_t> pins_;  // writers that held the key (0: topic) in turn
  std::map<std::uint32_t, std::uint64_t> intruders_;
  std::optional<std::chrono::steady_clock::time_point> matched_since_;  // matchedSince()
  MatchedProcesses matched_;                                            // matchedWith()
};

}  // namespace swarm::dds
