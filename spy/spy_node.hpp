#pragma once
// swarm-spy's DDS side: one participant that listens to discovery (participants with their liveliness,
// every writer and reader with its QoS) and opens readers on the swarm's topics that only ever take
// samples. Readers use the "spy" profile (best effort, volatile: a writer never waits for a spy) or, on the
// topics whose last samples survive for late joiners, "spy-latched" (deploy/qos/skyswarm_qos.xml). What it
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
// The topics whose last samples survive for late joiners: a watcher reads them reliably and transient local
// (QoS profile "spy-latched"), the others best effort and volatile ("spy"), so that no writer waits for it.
bool latched(const std::string& topic);

// A received sample: its agent_id, its serialized size, when it arrived, its content.
struct Sample {
  std::uint32_t agent_id = 0;
  std::size_t bytes = 0;
  double arrival = 0.0;  // steady clock, seconds since its epoch
  std::string writer;    // GUID prefix (hex) of the participant that wrote it
  nlohmann::json value;
};

// Samples of one topic, as they arrive.
class Stream {
 public:
  virtual ~Stream() = default;
  // Hands every sample that arrived since the last call to `on`, oldest first.
  virtual void take(const std::function<void(Sample&&)>& on) = 0;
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

  // A reader of `topic` (one of swarmTopics(); throws std::invalid_argument for another name). With
  // `history`, a topic whose writers keep their last samples for late joiners hands them over at once (the
  // "spy-latched" profile); without, every reader is best effort and volatile ("spy": live samples only, for
  // rates).
  std::unique_ptr<Stream> open(const std::string& topic, bool history = true);
  // Rung on every arrival of any open stream.
  Wakeup& wakeup() { return wakeup_; }

 private:
  class Listener;
  dds::DdsOptions options_;
  Wakeup wakeup_;
  std::unique_ptr<Listener> listener_;
  std::unique_ptr<dds::Participant> participant_;
};

}  // namespace swarm::spy
