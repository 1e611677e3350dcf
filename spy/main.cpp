// swarm-spy: inspect a running swarm, like `ros2 node list` / `ros2 topic list|echo|hz|bw|info` and Fast DDS
// Spy. Passive: it only ever reads (best effort where it can), so it changes nothing in a lockstep run.
//   swarm-spy participants            every process on the domain: role, host, pid, alive / lost / left, the
//                                     agent ids its samples speak for (and a warning where two speak for one)
//   swarm-spy topics                  every topic: type, writers, readers, measured rate
//   swarm-spy echo TOPIC              samples as YAML (or --json lines); --agent K --count N --field a.b --full
//   swarm-spy hz TOPIC / bw TOPIC     rate / bandwidth per agent and in total
//   swarm-spy info TOPIC [-v]         every endpoint with its QoS
//   swarm-spy record [--out F.mcap]   every topic to MCAP until Ctrl-C; --topics T.. --no-scans --duration S
//                                     --scenario FILE (attached, for replay)
//   swarm-spy play FILE.mcap          write a recording back onto the domain; --rate R, --wait S
// Common options, before or after the verb: --domain N (or SWARM_DOMAIN), --qos-profile (default localhost-udp:
// no shared memory, so a killed spy leaves nothing behind), --qos-file. Exit status: 0, 1 when nothing arrived within --timeout, 2
// on bad arguments or a DDS error.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "common/core/paths.hpp"
#include "common/dds/options.hpp"
#include "common/dds/participant.hpp"
#include "spy/spy_model.hpp"
#include "common/record/mcap.hpp"
#include "spy/recorder.hpp"
#include "spy/spy_node.hpp"

namespace {

using Clock = std::chrono::steady_clock;
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
double steadySeconds(Clock::time_point t) { return std::chrono::duration<double>(t.time_since_epoch()).count(); }

// Samples that arrive this soon after a reader opens are the writers' history (transient local topics hand
// their last samples to a new reader at once): they are shown by echo but left out of rates.
constexpr double kHistoryBurst = 0.5;  // [s]

// Sleeps on the spy's doorbell until `seconds` passed or a signal came; calls `tick` after every ring.
template <class F>
void runFor(swarm::spy::Spy& spy, double seconds, F tick) {
  const auto t0 = Clock::now();
  while (!g_stop && secondsSince(t0) < seconds) {
    spy.wakeup().waitFor([] { return false; }, std::chrono::milliseconds(50));
    tick();
  }
}

bool knownTopic(const std::string& topic) {
  for (const std::string& t : swarm::spy::swarmTopics()) {
    if (t == topic) return true;
  }
  return false;
}

// swarm-spy record: every chosen topic's samples, in CDR, into an MCAP file (spy/recorder.hpp).
int recordMission(swarm::spy::Spy& spy, const swarm::dds::DdsOptions& options, const std::string& out,
                  std::vector<std::string> topics, bool no_scans, std::optional<double> duration,
                  const std::string& scenario_file, const std::vector<std::string>& meta) {
  if (topics.empty()) topics = swarm::spy::swarmTopics();
  if (no_scans) topics.erase(std::remove(topics.begin(), topics.end(), "swarm/lidar"), topics.end());
  swarm::spy::RecordingInfo info;
  info.qos_profile = options.profile;
  info.domain = options.domain;
  for (const std::string& kv : meta) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::fprintf(stderr, "swarm-spy: --meta %s: expected KEY=VALUE\n", kv.c_str());
      return 2;
    }
    info.mission[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  if (!scenario_file.empty()) {
    std::ifstream in(swarm::resolveScenario(scenario_file));
    if (!in) {
      std::fprintf(stderr, "swarm-spy: --scenario %s: no such file or shipped scenario\n", scenario_file.c_str());
      return 2;
    }
    info.scenario_yaml.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    info.scenario_name = "scenario.yaml";
  }
  std::unique_ptr<swarm::spy::Recorder> made;
  try {
    made = std::make_unique<swarm::spy::Recorder>(out, info);
  } catch (const std::runtime_error& e) {  // --out names a file that cannot be made: bad input
    std::fprintf(stderr, "swarm-spy: --out %s\n", e.what());
    return 2;
  }
  swarm::spy::Recorder& recorder = *made;
  std::vector<std::pair<std::string, std::unique_ptr<swarm::spy::Stream>>> streams;
  for (const std::string& t : topics) streams.emplace_back(t, spy.open(t, true, swarm::spy::Content::kCdr));
  // Arrivals are on the steady clock; log times on the system clock.
  const auto system0 = std::chrono::system_clock::now();
  const double steady0 = steadySeconds(Clock::now());
  const auto systemNs = [&](double arrival) {
    return static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(system0.time_since_epoch()).count() +
        static_cast<std::int64_t>((arrival - steady0) * 1e9));
  };
  // Each turn's samples go into the file in the order they arrived, across topics (a replay feeds them in
  // file order: swarm-agent --replay).
  struct Taken {
    const std::string* topic;
    const swarm::spy::Stream* stream;
    swarm::spy::Sample sample;
  };
  std::vector<Taken> taken;
  const auto drain = [&] {
    taken.clear();
    for (auto& [name, stream] : streams) {
      stream->take([&, &n = name, &st = *stream](swarm::spy::Sample&& s) { taken.push_back({&n, &st, std::move(s)}); });
    }
    std::stable_sort(taken.begin(), taken.end(),
                     [](const Taken& a, const Taken& b) { return a.sample.arrival < b.sample.arrival; });
    for (const Taken& t : taken) recorder.add(*t.topic, *t.stream, t.sample, systemNs(t.sample.arrival));
  };
  // On stdout: the line a launcher waits for.
  std::printf("swarm-spy: recording %zu topics on domain %d to %s (Ctrl-C ends it)\n", topics.size(), options.domain,
              out.c_str());
  std::fflush(stdout);
  runFor(spy, duration.value_or(1e12), drain);
  drain();
  recorder.close();
  std::fprintf(stderr, "swarm-spy: %llu messages in %s\n", static_cast<unsigned long long>(recorder.messages()),
               out.c_str());
  return 0;
}

// swarm-spy play: a recording's samples written back onto a domain at their recorded pace (times `rate`).
// Exit 2 for a file that is not a readable recording.
int playRecording(const swarm::dds::DdsOptions& options, const std::string& file, double rate, double wait_s) {
  std::unique_ptr<swarm::record::McapReader> reader;
  try {
    reader = std::make_unique<swarm::record::McapReader>(file);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "swarm-spy: %s\n", e.what());
    return 2;
  }
  const swarm::record::McapSummary& summary = reader->summary();
  if (!summary.complete) std::fprintf(stderr, "swarm-spy: %s: %s; playing what is there\n", file.c_str(), summary.problem.c_str());
  swarm::spy::Publisher publisher(options);
  // Every writer first, and a moment for readers to match them: no sample goes out before they can take it.
  for (const auto& [id, c] : summary.channels) {
    if (!knownTopic(c.topic) || c.message_encoding != "cdr") {
      std::fprintf(stderr, "swarm-spy: %s: channel %u (%s, %s) is not a swarm topic in CDR\n", file.c_str(), id,
                   c.topic.c_str(), c.message_encoding.c_str());
      return 2;
    }
    const auto agent = c.metadata.find("agent_id");
    std::uint32_t agent_id = 0;
    if (agent != c.metadata.end()) {
      char* end = nullptr;
      const unsigned long v = std::strtoul(agent->second.c_str(), &end, 10);
      if (agent->second.empty() || *end != '\0' || v > 0xFFFFFFFFul) {
        std::fprintf(stderr, "swarm-spy: %s: channel %u (%s): agent_id '%s' is not an agent id\n", file.c_str(), id,
                     c.topic.c_str(), agent->second.c_str());
        return 2;
      }
      agent_id = static_cast<std::uint32_t>(v);
    }
    publisher.prepare(c.topic, agent_id);
  }
  std::printf("swarm-spy: playing %s (%llu messages) on domain %d at %gx\n", file.c_str(),
              static_cast<unsigned long long>(summary.statistics.message_count), options.domain, rate);
  std::fflush(stdout);
  std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));
  const auto wall0 = Clock::now();
  std::optional<std::uint64_t> first;
  std::uint64_t played = 0, refused = 0;
  reader->forEachMessage([&](const swarm::record::McapMessage& m) {
    if (g_stop) return;
    if (!first) first = m.log_time;
    const auto due = wall0 + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(static_cast<double>(m.log_time - std::min(m.log_time, *first)) * 1e-9 / rate));
    std::this_thread::sleep_until(due);
    const std::string& topic = summary.channels.at(m.channel_id).topic;
    if (publisher.write(topic, m.data)) {
      ++played;
    } else {
      ++refused;
    }
  });
  std::this_thread::sleep_for(std::chrono::duration<double>(wait_s));  // the last samples reach their readers
  std::fprintf(stderr, "swarm-spy: played %llu messages%s\n", static_cast<unsigned long long>(played),
               refused > 0 ? (", " + std::to_string(refused) + " did not decode or were refused").c_str() : "");
  return refused > 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("swarm-spy: inspect a running skyswarm (participants, topics, echo, hz, bw, info)");
  app.require_subcommand(1);
  // The common options work before the verb and after it, as in `ros2 topic list --...`.
  app.fallthrough();
  swarm::dds::DdsFlags dds_flags("localhost-udp");
  dds_flags.addTo(app);

  double discovery_s = 3.0;
  auto* participants =
      app.add_subcommand("participants", "every process on the domain, with role, host, pid and liveness");
  participants->add_option("--duration", discovery_s, "listen this long before printing [s]")
      ->check(CLI::PositiveNumber);

  auto* topics = app.add_subcommand("topics", "every topic: type, writers, readers and measured rate");
  topics->add_option("--duration", discovery_s, "listen and measure this long [s]")->check(CLI::PositiveNumber);

  std::string topic, field;
  std::optional<std::uint32_t> agent;
  std::optional<int> count;
  double timeout_s = 10.0;
  bool json = false, full = false, verbose = false;
  std::optional<double> duration;
  double every_s = 2.0;
  auto* echo = app.add_subcommand("echo", "print samples of a topic");
  echo->add_option("topic", topic, "e.g. swarm/pose")->required();
  echo->add_option("--agent", agent, "only this agent_id");
  echo->add_option("--count", count, "stop after this many samples")->check(CLI::PositiveNumber);
  echo->add_option("--timeout", timeout_s, "exit 1 when no sample arrives for this long [s]")
      ->check(CLI::PositiveNumber);
  echo->add_flag("--json", json, "one JSON object per line");
  echo->add_option("--field", field, "print only this member (dotted path, e.g. position.x or waypoints.0)");
  echo->add_flag("--full", full, "print long arrays (lidar ranges and points) whole, not summarised");

  auto* hz = app.add_subcommand("hz", "rate of a topic, per agent and in total");
  auto* bw = app.add_subcommand("bw", "bandwidth of a topic, per agent and in total");
  for (CLI::App* c : {hz, bw}) {
    c->add_option("topic", topic, "e.g. swarm/pose")->required();
    c->add_option("--agent", agent, "only this agent_id");
    c->add_option("--duration", duration, "stop after this long (default: until Ctrl-C) [s]")
        ->check(CLI::PositiveNumber);
    c->add_option("--every", every_s, "print the table this often [s]")->check(CLI::PositiveNumber);
  }

  auto* info = app.add_subcommand("info", "every endpoint of a topic with its QoS");
  info->add_option("topic", topic, "e.g. swarm/pose")->required();
  info->add_flag("-v,--verbose", verbose, "with GUIDs and locators");
  info->add_option("--duration", discovery_s, "listen this long before printing [s]")->check(CLI::PositiveNumber);

  std::string out = "recording.mcap", scenario_file;
  std::vector<std::string> record_topics;
  bool no_scans = false;
  auto* record = app.add_subcommand("record", "write every topic (or --topics) to an MCAP file until Ctrl-C or --duration");
  record->add_option("--out", out, "the MCAP file (replaced)");
  record->add_option("--topics", record_topics, "only these topics (default: every swarm topic)");
  record->add_flag("--no-scans", no_scans, "leave swarm/lidar out (most of a recording's size)");
  record->add_option("--duration", duration, "stop after this long [s]")->check(CLI::PositiveNumber);
  record->add_option("--scenario", scenario_file,
                     "attach this scenario file, or a shipped scenario by name (what swarm-agent --replay needs)");
  std::vector<std::string> record_meta;
  record->add_option("--meta", record_meta,
                     "KEY=VALUE into the recording's skyswarm metadata (swarm-launch: clock, command, references)");

  std::string play_file;
  double rate = 1.0, wait_s = 1.0;
  auto* play = app.add_subcommand("play", "write a recording's samples back onto the domain at their recorded pace");
  play->add_option("file", play_file, "an MCAP recording (swarm-spy record, swarm-launch --record)")
      ->required()
      ->check(CLI::ExistingFile);
  play->add_option("--rate", rate, "times the recorded pace")->check(CLI::PositiveNumber);
  play->add_option("--wait", wait_s, "before the first sample and after the last, for readers to match [s]")
      ->check(CLI::NonNegativeNumber);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  for (const std::string& t : record_topics) {
    if (!knownTopic(t)) topic = t;  // refused below, with the list
  }
  if (!topic.empty() && !knownTopic(topic)) {
    std::string known;
    for (const std::string& t : swarm::spy::swarmTopics()) known += " " + t;
    std::fprintf(stderr, "swarm-spy: unknown topic '%s'; the swarm's topics:%s\n", topic.c_str(), known.c_str());
    return 2;
  }

  try {
    swarm::dds::DdsOptions options = dds_flags.finish();
    if (*play) return playRecording(options, play_file, rate, wait_s);
    options.super_client = true;  // through a discovery server, learn every endpoint (not only our matches)
    swarm::spy::Spy spy(options);

    if (*participants) {
      // Which agent ids each participant's samples speak for, from the agents' topics.
      std::vector<std::unique_ptr<swarm::spy::Stream>> streams;
      for (const char* t : {"swarm/control", "swarm/pose", "swarm/status", "swarm/path", "swarm/priority",
                            "swarm/trajectory"}) {
        streams.push_back(spy.open(t));
      }
      std::map<std::string, std::set<std::uint32_t>> spoke;  // by participant GUID prefix
      runFor(spy, discovery_s, [&] {
        for (auto& s : streams) s->take([&](swarm::spy::Sample&& x) { spoke[x.writer].insert(x.agent_id); });
      });
      std::vector<swarm::spy::ParticipantInfo> ps = spy.participants();
      for (swarm::spy::ParticipantInfo& p : ps) {
        if (const auto it = spoke.find(p.guid); it != spoke.end()) p.speaks_for.assign(it->second.begin(), it->second.end());
      }
      std::cout << swarm::spy::participantsTable(ps) << std::flush;
      return 0;
    }
    if (*topics) {
      std::map<std::string, std::unique_ptr<swarm::spy::Stream>> streams;
      std::map<std::string, swarm::spy::RateMeter> meters;
      for (const std::string& t : swarm::spy::swarmTopics()) streams[t] = spy.open(t, false);
      const double t0 = steadySeconds(Clock::now());
      runFor(spy, discovery_s, [&] {
        for (auto& [name, s] : streams) {
          s->take([&](swarm::spy::Sample&& sample) {
            if (sample.arrival - t0 > kHistoryBurst) meters[name].add(sample.agent_id, sample.arrival, sample.bytes);
          });
        }
      });
      // Summed per-agent rates; a topic with too few samples for that gets its samples per second over the
      // window (one sample in it is a rate too).
      std::map<std::string, double> rates;
      for (const auto& [name, m] : meters) {
        const swarm::spy::RateStats total = m.total();
        rates[name] = total.rate_hz > 0
                          ? total.rate_hz
                          : static_cast<double>(total.count) / std::max(1e-3, discovery_s - kHistoryBurst);
      }
      std::cout << swarm::spy::topicsTable(swarm::spy::summarizeTopics(spy.endpoints(), rates)) << std::flush;
      return 0;
    }
    if (*record) return recordMission(spy, options, out, record_topics, no_scans, duration, scenario_file, record_meta);
    if (*info) {
      runFor(spy, discovery_s, [] {});
      std::cout << swarm::spy::infoText(topic, spy.endpoints(), verbose) << std::flush;
      return 0;
    }
    auto stream = spy.open(topic, bool(*echo));  // rates count live samples only
    if (*echo) {
      int printed = 0;
      bool no_such_field = false;
      auto last = Clock::now();
      while (!g_stop && (!count || printed < *count)) {
        spy.wakeup().waitFor([] { return false; }, std::chrono::milliseconds(50));
        stream->take([&](swarm::spy::Sample&& s) {
          if ((agent && s.agent_id != *agent) || (count && printed >= *count) || no_such_field) return;
          nlohmann::json value = full ? std::move(s.value) : swarm::spy::summarized(s.value);
          if (!field.empty()) {
            const auto f = swarm::spy::field(value, field);
            if (!f) {
              no_such_field = true;
              return;
            }
            value = *f;
          }
          if (json) {
            std::cout << value.dump() << "\n";
          } else {
            std::cout << swarm::spy::toYaml(value) << "---\n";
          }
          ++printed;
          last = Clock::now();
        });
        std::cout << std::flush;
        if (no_such_field) {
          std::fprintf(stderr, "swarm-spy: %s has no member '%s'\n", topic.c_str(), field.c_str());
          return 2;
        }
        if (secondsSince(last) > timeout_s) {
          std::fprintf(stderr, "swarm-spy: no %s sample%s for %.3g s\n", topic.c_str(),
                       agent ? (" of agent " + std::to_string(*agent)).c_str() : "", timeout_s);
          return 1;
        }
      }
      return 0;
    }
    // hz / bw
    swarm::spy::RateMeter meter;
    const auto t0 = Clock::now();
    double next_print = every_s;
    runFor(spy, duration.value_or(1e12), [&] {
      stream->take([&](swarm::spy::Sample&& s) {
        if ((!agent || s.agent_id == *agent) && s.arrival - steadySeconds(t0) > kHistoryBurst) {
          meter.add(s.agent_id, s.arrival, s.bytes);
        }
      });
      if (!duration && secondsSince(t0) >= next_print) {
        next_print += every_s;
        std::cout << (*hz ? swarm::spy::hzTable(meter) : swarm::spy::bwTable(meter)) << "\n" << std::flush;
      }
    });
    std::cout << (*hz ? swarm::spy::hzTable(meter) : swarm::spy::bwTable(meter)) << std::flush;
    return meter.total().count > 0 ? 0 : 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "swarm-spy: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // not the input's fault (exit 2 is bad input only)
    std::fprintf(stderr, "swarm-spy: %s\n", e.what());
    return 1;
  }
}
