#pragma once
// Typed DataWriter with RAII. QoS: the data_writer profile named after the topic.

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <cstdint>
#include <deque>
#include <string>

#include "common/dds/matched_processes.hpp"
#include "common/dds/participant.hpp"
#include "common/dds/resource_limits.hpp"
#include "common/dds/topics.hpp"

namespace swarm::dds {

template <class T>
class Writer {
 public:
  using Traits = TopicTraits<T>;

  // `partition`: "" for the default partition; agentPartition(K) for agent K's data (participant.hpp).
  explicit Writer(Participant& participant, const std::string& topic_name = Traits::kTopic,
                  const std::string& partition = "")
      : participant_(participant), partition_(partition) {
    if (Traits::kPerAgent && partition_.empty()) {  // no reader would hear it (participant.hpp)
      throw DdsError(topic_name + " is one vehicle's topic: its writer belongs in that agent's partition");
    }
    auto* topic = participant.topic(topic_name, Traits::kTypeName, &makeType);
    eprosima::fastdds::dds::DataWriterQos qos;
    if (participant.publisher(partition_)->get_datawriter_qos_from_profile(profileFor(topic_name), qos) !=
        ReturnCode_t::RETCODE_OK) {
      throw DdsError("no data_writer profile '" + profileFor(topic_name) + "' in " + participant.options().qos_file);
    }
    sizeWriter(qos, participant.options());
    writer_ =
        participant.publisher(partition_)
            ->create_datawriter(topic, qos, &listener_, eprosima::fastdds::dds::StatusMask::publication_matched());
    if (writer_ == nullptr) {
      throw DdsError("could not create a writer on " + topic_name + " in partition '" + partition_ +
                     "' with the QoS of profile '" + profileFor(topic_name) + "' in " + participant.options().qos_file +
                     (participant.options().secure() ? " (or this participant's permissions forbid it)" : ""));
    }
  }
  // Agent `agent_id`'s writer of its own data: in its partition, where readers take only that id.
  Writer(Participant& participant, std::uint32_t agent_id)
      : Writer(participant, Traits::kTopic, agentPartition(agent_id)) {
    static_assert(Traits::kPerAgent, "the world's topics are written in the default partition");
  }
  ~Writer() { participant_.publisher(partition_)->delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Returns false when the sample is past an IDL bound (readers would drop it) or the middleware refused it
  // (history full past its blocking time); lastRefusal() then says which.
  bool write(const T& sample) {
    if (!withinBounds(sample)) {
      last_refusal_ = "past an IDL bound";
      return false;
    }
    const ReturnCode_t rc = writer_->write(const_cast<T*>(&sample), eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
    if (rc == ReturnCode_t::RETCODE_OK) {
      if (keep_ > 0) {
        written_.push_back(sample);
        if (written_.size() > keep_) written_.pop_front();
      }
      return true;
    }
    last_refusal_ = rc == ReturnCode_t::RETCODE_TIMEOUT            ? "the middleware timed out (max_blocking_time)"
                    : rc == ReturnCode_t::RETCODE_OUT_OF_RESOURCES ? "the middleware is out of resources"
                                                                   : "the middleware refused it (code " +
                                                                         std::to_string(rc()) + ")";
    return false;
  }
  const std::string& lastRefusal() const { return last_refusal_; }

  // From here on, keeps a copy of the samples written, as many as the writer's history holds (one with
  // KEEP_ALL), oldest first (written()): a process that makes its participant anew writes them again on its
  // new writer, so that a reader that missed them on the old one still gets them (a transient-local history
  // goes with its writer). Like write(), for one thread only.
  void keepWritten() {
    const auto& history = writer_->get_qos().history();
    keep_ = history.kind == eprosima::fastdds::dds::KEEP_LAST_HISTORY_QOS ? static_cast<std::size_t>(history.depth) : 1;
  }
  const std::deque<T>& written() const { return written_; }

  // Readers currently matched (for start-up barriers and tests).
  int matchedReaders() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

  // Whether a reader of that process (participant) is matched now.
  bool matchedWith(const eprosima::fastrtps::rtps::GuidPrefix_t& process) const {
    return listener_.matched.has(process);
  }

  // Blocks until every sample written so far is acknowledged by all reliable readers, or `seconds` pass.
  bool waitForAcknowledgments(double seconds) {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(seconds)) == ReturnCode_t::RETCODE_OK;
  }

  eprosima::fastdds::dds::DataWriter* raw() const { return writer_; }

 private:
  static eprosima::fastdds::dds::TopicDataType* makeType() { return new CheckedType<T>(); }
  struct Listener : eprosima::fastdds::dds::DataWriterListener {
    void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                                const eprosima::fastdds::dds::PublicationMatchedStatus& status) override {
      matched.changed(status.last_subscription_handle, status.current_count_change);
    }
    MatchedProcesses matched;
  };
  static std::string profileFor(const std::string& topic_name) { return topic_name; }

  Participant& participant_;
  std::string partition_;
  Listener listener_;  // the middleware calls it until the destructor has deleted writer_
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::string last_refusal_;
  std::size_t keep_ = 0;  // keepWritten()
  std::deque<T> written_;
};

}  // namespace swarm::dds
