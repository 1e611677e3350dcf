#pragma once
// swarm-spy's DDS side: one participant that listens to discovery (participants with their liveliness,
// every writer and reader with its QoS) and opens readers on the swarm's topics that only ever take
// samples. Readers use the "spy" profile (best effort, volatile: a writer never waits for a spy) or, on the
// topics whose last samples survive for late joiners, "spy-latched", or, to record, "spy-every" (reliable;
// deploy/qos/skyswarm_qos.xml). What it
// learns goes into the DDS-free model (spy_model.hpp).

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/core/wakeup.hpp"
#include "common/dds/options.hpp"
#include "spy/spy_model.hpp"

namespace swarm::dds {
class Participant;
}

namespace swarm::spy {

// Every topic of the swarm, in the order tools list them.
const std::vector<std::string>& swarmTopics();
bool isSwarmTopic(const std::string& topic);
// The topics whose last samples survive for late joiners: a watcher reads them reliably and transient local
// (QoS profile "spy-latched"), the others best effort and volatile ("spy"), so that no writer waits for it.
bool latched(const std::string& topic);

// What a stream hands over of each sample: its content as JSON (echo), or as it travelled, in CDR (record).
enum class Content { kJson, kCdr };

// Which samples a stream is after.
enum class Reading {
  kLive,    // live samples only, best effort and volatile ("spy"): for rates
  kLatest,  // as kLive, but a topic whose writers keep their last samples hands them over at once ("spy-latched")
  kEvery,   // as kLatest, and the streams read reliably ("spy-every"), so that a loaded host drops none: for
            // recording. Their writers keep a bounded history (KEEP_LAST), so none ever waits for the reader.
};

// A received sample: its agent_id, its serialized size, when it arrived, its content.
struct Sample {
  std::uint32_t agent_id = 0;
  std::size_t bytes = 0;
  double arrival = 0.0;        // steady clock, seconds since its epoch
  std::int64_t source_ns = 0;  // DDS source timestamp: the writer's clock when it wrote the sample
  double stamp = 0.0;          // header.stamp (sim time)
  std::string writer;          // GUID prefix (hex) of the participant that wrote it
  nlohmann::json value;        // Content::kJson
  // Content::kCdr: the sample serialized by its type support, encapsulation header first. The swarm's types
  // are final and plain CDR, so these are the bytes the writer sent.
  std::vector<std::uint8_t> cdr;
};

// Samples of one topic, as they arrive.
class Stream {
 public:
  virtual ~Stream() = default;
  // Hands every sample that arrived since the last call to `on`, oldest first.
  virtual void take(const std::function<void(Sample&&)>& on) = 0;
  virtual std::string typeName() const = 0;  // e.g. swarm::Pose
  virtual bool perAgent() const = 0;         // written in its agent's partition
};

class Spy {
 public:
  explicit Spy(const dds::DdsOptions& options);
  ~Spy();
  Spy(const Spy&) = delete;
  Spy& operator=(const Spy&) = delete;

  // What discovery has told so far.
  std::vector<ParticipantInfo> participants() const;
  std::vector<EndpointInfo> endpoints() const;

  // A reader of `topic` (one of swarmTopics(); throws std::invalid_argument for another name).
  std::unique_ptr<Stream> open(const std::string& topic, Reading reading = Reading::kLatest,
                               Content content = Content::kJson);
  // Rung on every arrival of any open stream.
  Wakeup& wakeup() { return wakeup_; }

 private:
  class Listener;
  dds::DdsOptions options_;
  Wakeup wakeup_;
  std::unique_ptr<Listener> listener_;
  std::unique_ptr<dds::Participant> participant_;
};

// swarm-spy play's DDS side: writes recorded samples back onto a domain, each in its agent's partition (the
// world's topics in the default one), with the topic's own writer QoS, so that the spy and the live view see a
// recording as they see a live swarm. One writer per topic and agent.
class Publisher {
 public:
  explicit Publisher(const dds::DdsOptions& options);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;
  // Makes the writer of `topic` for `agent_id` now, so that readers have matched it before its first sample.
  void prepare(const std::string& topic, std::uint32_t agent_id);
  // Writes a sample of `topic` given as its CDR bytes (encapsulation first). Throws std::invalid_argument for
  // a topic that is not the swarm's; false when the bytes do not decode as the topic's type, or the middleware
  // refused the sample.
  bool write(const std::string& topic, const std::vector<std::uint8_t>& cdr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace swarm::spy
