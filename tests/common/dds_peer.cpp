// The second process of the DDS tests. Modes:
//   echo           republish every swarm/pose sample with agent_id k < 100 as agent_id k + 100
//   publish-paths  publish swarm/path versions 1..5 for agents 1..3, print "PUBLISHED", then stay up
//   publish-scans  publish a swarm/lidar scan for agents 1..3 every 50 ms
//   publish-oversized-path
//                  as a writer that ignores the IDL's bounds: swarm/path version 1 of agent 1 with more
//                  waypoints than MAX_WAYPOINTS (a type that declares no bound), then a valid version 2
//   inject         a participant that forges the swarm: every 5 ms an ended swarm/clock, agent 2's swarm/pose
//                  and swarm/path (in its partition) and full-throttle swarm/control for agent 1; reads
//                  swarm/clock and swarm/pose. A writer its own participant refuses (DDS Security's access
//                  control) is left out. Prints "READY", and at the end
//                  "HEARD <participants> <endpoints> <samples> WROTE <rounds> WRITERS <writers>": the other
//                  participants it discovered, their readers and writers it discovered, their samples it
//                  read, and how many of its four writers it could create. A participant that skips the
//                  project's own checks runs it with --qos-file: a profile that carries DDS Security
//                  properties of the test's making
// Each mode runs until SIGTERM or --seconds pass. Uses the localhost profile and the given domain.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "common/dds/reader.hpp"
#include "common/dds/writer.hpp"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

swarm::LidarScan makeScan(std::uint32_t id, unsigned long long seq) {
  swarm::LidarScan s;
  s.agent_id(id);
  s.header().seq(seq);
  s.header().stamp(0.1 * static_cast<double>(seq));
  s.channels(16);
  s.azimuth_count(360);
  s.range_max(30.0);
  s.ranges().assign(16 * 360, static_cast<float>(id));
  s.points().resize(16 * 360);
  return s;
}

// swarm::Path as another implementation might declare it: unbounded, with room for any sample.
class UnboundedPath : public swarm::PathPubSubType {
 public:
  UnboundedPath() { m_typeSize = 4u << 20; }
  bool is_bounded() const override { return false; }
};

swarm::Path makePath(std::uint32_t version, std::size_t waypoints) {
  swarm::Path p;
  p.agent_id(1);
  p.header().seq(version);
  p.version(version);
  p.waypoints(std::vector<swarm::Vec3>(waypoints));
  return p;
}

// What the participant learns of others (not of itself).
struct DiscoveryCounter : eprosima::fastdds::dds::DomainParticipantListener {
  using Prefix = eprosima::fastrtps::rtps::GuidPrefix_t;
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT &&
        info.info.m_guid.guidPrefix != p->guid().guidPrefix) {
      ++participants;
    }
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER &&
        info.info.guid().guidPrefix != p->guid().guidPrefix) {
      ++endpoints;
    }
  }
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* p,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER &&
        info.info.guid().guidPrefix != p->guid().guidPrefix) {
      ++endpoints;
    }
  }
  std::atomic<int> participants{0}, endpoints{0};
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("skyswarm DDS test peer");
  std::string mode;
  double seconds = 30.0;
  swarm::dds::DdsFlags dds_flags;
  app.add_option("mode", mode)->required()->check(CLI::IsMember({"echo", "publish-paths", "publish-scans", "publish-oversized-path", "inject"}));
  app.add_option("--seconds", seconds);
  dds_flags.addTo(app);
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGINT, onSignal);

  DiscoveryCounter discovery;
  swarm::dds::Participant participant(dds_flags.finish(), "swarm_test_peer", &discovery);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  auto running = [&] { return !g_stop && std::chrono::steady_clock::now() < deadline; };

  if (mode == "echo") {
    swarm::Wakeup wakeup;
    swarm::dds::Reader<swarm::Pose> reader(participant, {256, std::nullopt, "", &wakeup, "", ""});
    swarm::dds::Writer<swarm::Pose> writer(participant, 101);
    std::cout << "READY" << std::endl;
    while (running()) {
      wakeup.waitFor([&] { return reader.received() > 0 || !running(); }, std::chrono::milliseconds(100));
      for (swarm::Pose p : reader.take()) {
        if (p.agent_id() >= 100) continue;
        p.agent_id(p.agent_id() + 100);
        writer.write(p);
      }
    }
  } else if (mode == "inject") {
    swarm::dds::ReaderOptions queued;
    queued.queue_capacity = 1 << 16;
    swarm::dds::Reader<swarm::Clock> clock(participant, queued);
    queued.partition = "agent-*";  // (what an agent may read under DDS Security)
    swarm::dds::Reader<swarm::Pose> poses(participant, queued);
    // Each writer its participant allows (null where refused).
    auto allowed = [&](auto make) -> decltype(make()) {
      try {
        return make();
      } catch (const swarm::dds::DdsError& e) {
        std::cerr << "swarm_test_peer: refused: " << e.what() << std::endl;
        return nullptr;
      }
    };
    using swarm::dds::Writer;
    auto clock_w = allowed([&] { return std::make_unique<Writer<swarm::Clock>>(participant); });
    auto pose_w = allowed([&] { return std::make_unique<Writer<swarm::Pose>>(participant, 2); });
    auto path_w = allowed([&] { return std::make_unique<Writer<swarm::Path>>(participant, 2); });
    auto command_w = allowed([&] { return std::make_unique<Writer<swarm::ControlCommand>>(participant, 1); });
    const int writers = (clock_w != nullptr) + (pose_w != nullptr) + (path_w != nullptr) + (command_w != nullptr);
    std::cout << "READY" << std::endl;
    unsigned long long rounds = 0;
    for (unsigned long long seq = 1ull << 40; running(); ++seq, ++rounds) {
      swarm::Clock end;
      end.header().seq(seq);
      end.tick(seq);
      end.phase(swarm::PHASE_ENDED);
      if (clock_w) clock_w->write(end);
      swarm::Pose pose;
      pose.agent_id(2);
      pose.header().seq(seq);
      pose.orientation().w(1.0);
      if (pose_w) pose_w->write(pose);
      swarm::Path path = makePath(static_cast<std::uint32_t>(seq), 2);
      path.agent_id(2);
      if (path_w) path_w->write(path);
      swarm::ControlCommand cmd;
      cmd.agent_id(1);
      cmd.header().seq(seq);
      cmd.rotor_speed({2000.0, 2000.0, 2000.0, 2000.0});
      cmd.armed(true);
      if (command_w) command_w->write(cmd);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const auto own = participant.raw()->guid().guidPrefix;
    int theirs = 0;
    for (const auto& r : clock.takeReceived()) theirs += r.writer != own;
    for (const auto& r : poses.takeReceived()) theirs += r.writer != own;
    std::cout << "HEARD " << discovery.participants << " " << discovery.endpoints << " " << theirs << " WROTE "
              << rounds << " WRITERS " << writers << std::endl;
  } else if (mode == "publish-paths") {
    std::vector<std::unique_ptr<swarm::dds::Writer<swarm::Path>>> writers;  // each agent's, in its partition
    for (std::uint32_t id = 1; id <= 3; ++id) {
      writers.push_back(std::make_unique<swarm::dds::Writer<swarm::Path>>(participant, id));
    }
    for (std::uint32_t version = 1; version <= 5; ++version) {
      for (std::uint32_t id = 1; id <= 3; ++id) {
        swarm::Path p;
        p.agent_id(id);
        p.header().seq(version);
        p.version(version);
        p.priority(static_cast<int>(id));
        for (std::uint32_t w = 0; w < version; ++w) {
          swarm::Vec3 v;
          v.x(id);
          v.y(w);
          p.waypoints().push_back(v);
        }
        writers[id - 1]->write(p);
      }
    }
    std::cout << "PUBLISHED" << std::endl;
    while (running()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } else if (mode == "publish-oversized-path") {
    namespace fdds = eprosima::fastdds::dds;
    fdds::TypeSupport type(new UnboundedPath());
    type->auto_fill_type_information(false);  // as every skyswarm participant (common/dds/participant.cpp)
    if (type.register_type(participant.raw()) != ReturnCode_t::RETCODE_OK) return 1;
    fdds::Topic* topic = participant.raw()->create_topic("swarm/path", type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::DataWriterQos qos;
    fdds::Publisher* publisher = participant.publisher(swarm::dds::agentPartition(1));
    publisher->get_datawriter_qos_from_profile("swarm/path", qos);
    qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
    fdds::DataWriter* writer = publisher->create_datawriter(topic, qos);
    if (topic == nullptr || writer == nullptr) return 1;
    swarm::Path oversized = makePath(1, swarm::MAX_WAYPOINTS + 1000);
    swarm::Path valid = makePath(2, 3);
    if (!writer->write(&oversized) || !writer->write(&valid)) return 1;
    std::cout << "PUBLISHED" << std::endl;
    while (running()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    publisher->delete_datawriter(writer);
  } else {
    // Each agent's scans in its own partition, as the world writes them; plus a forger that writes agent 3's
    // key into agent 2's partition.
    std::vector<std::unique_ptr<swarm::dds::Writer<swarm::LidarScan>>> writers;
    for (std::uint32_t id = 1; id <= 3; ++id) {
      writers.push_back(std::make_unique<swarm::dds::Writer<swarm::LidarScan>>(
          participant, swarm::dds::TopicTraits<swarm::LidarScan>::kTopic, swarm::dds::agentPartition(id)));
    }
    swarm::dds::Writer<swarm::LidarScan> forger(participant, swarm::dds::TopicTraits<swarm::LidarScan>::kTopic,
                                                swarm::dds::agentPartition(2));
    std::cout << "READY" << std::endl;
    for (unsigned long long seq = 1; running(); ++seq) {
      for (std::uint32_t id = 1; id <= 3; ++id) writers[id - 1]->write(makeScan(id, seq));
      forger.write(makeScan(3, seq));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  return 0;
}
