#include "spy/spy_verbs.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "common/core/paths.hpp"
#include "common/dds/options.hpp"
#include "common/record/mcap.hpp"
#include "spy/recorder.hpp"
#include "spy/spy_model.hpp"
#include "spy/spy_node.hpp"

namespace swarm::spy {
namespace {

using SteadyClock = std::chrono::steady_clock;
std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

double secondsSince(SteadyClock::time_point t0) { return std::chrono::duration<double>(SteadyClock::now() - t0).count(); }
double steadySeconds(SteadyClock::time_point t) { return std::chrono::duration<double>(t.time_since_epoch()).count(); }

// Samples that arrive this soon after a reader opens are the writers' history (transient local topics hand
// their last samples to a new reader at once): they are shown by echo but left out of rates.
constexpr double kHistoryBurst = 0.5;  // [s]

// Sleeps on the spy's doorbell until `seconds` passed or a signal came; calls `tick` after every ring.
template <class F>
void runFor(Spy& spy, double seconds, F tick) {
  const auto t0 = SteadyClock::now();
  while (!g_stop && secondsSince(t0) < seconds) {
    spy.wakeup().waitFor([] { return false; }, std::chrono::milliseconds(50));
    tick();
  }
}

// swarm-spy record: every chosen topic's samples, in CDR, into an MCAP file (spy/recorder.hpp).
int recordMission(Spy& spy, const dds::DdsOptions& options, const SpyArgs& a) {
  const std::string& out = a.out;
  std::vector<std::string> topics = a.record_topics.empty() ? swarmTopics() : a.record_topics;
  if (a.no_scans) topics.erase(std::remove(topics.begin(), topics.end(), "swarm/lidar"), topics.end());
  RecordingInfo info;
  info.qos_profile = options.profile;
  info.domain = options.domain;
  for (const std::string& kv : a.meta) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::fprintf(stderr, "swarm-spy: --meta %s: expected KEY=VALUE\n", kv.c_str());
      return 2;
    }
    info.mission[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  if (!a.scenario_file.empty()) {
    std::ifstream in(resolveScenario(a.scenario_file));
    if (!in) {
      std::fprintf(stderr, "swarm-spy: --scenario %s: no such file or shipped scenario\n", a.scenario_file.c_str());
      return 2;
    }
    info.scenario_yaml.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    info.scenario_name = "scenario.yaml";
  }
  std::unique_ptr<Recorder> made;
  try {
    made = std::make_unique<Recorder>(out, info);
  } catch (const std::runtime_error& e) {  // --out names a file that cannot be made: bad input
    std::fprintf(stderr, "swarm-spy: --out %s\n", e.what());
    return 2;
  }
  Recorder& recorder = *made;
  std::vector<std::pair<std::string, std::unique_ptr<Stream>>> streams;
  for (const std::string& t : topics) streams.emplace_back(t, spy.open(t, Reading::kEvery, Content::kCdr));
  // Arrivals are on the steady clock; log times on the system clock.
  const auto system0 = std::chrono::system_clock::now();
  const double steady0 = steadySeconds(SteadyClock::now());
  const auto systemNs = [&](double arrival) {
    return static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(system0.time_since_epoch()).count() +
        static_cast<std::int64_t>((arrival - steady0) * 1e9));
  };
  // Each turn's samples go into the file in the order they arrived, across topics (a replay feeds them in
  // file order: swarm-agent --replay).
  struct Taken {
    const std::string* topic;
    const Stream* stream;
    Sample sample;
  };
  std::vector<Taken> taken;
  const auto drain = [&] {
    taken.clear();
    for (auto& [name, stream] : streams) {
      stream->take([&, &n = name, &st = *stream](Sample&& s) { taken.push_back({&n, &st, std::move(s)}); });
    }
    std::stable_sort(taken.begin(), taken.end(),
                     [](const Taken& x, const Taken& y) { return x.sample.arrival < y.sample.arrival; });
    for (const Taken& t : taken) recorder.add(*t.topic, *t.stream, t.sample, systemNs(t.sample.arrival));
  };
  // On stdout: the line a launcher waits for.
  std::printf("swarm-spy: recording %zu topics on domain %d to %s (Ctrl-C ends it)\n", topics.size(), options.domain,
              out.c_str());
  std::fflush(stdout);
  runFor(spy, a.duration.value_or(1e12), drain);
  drain();
  recorder.close();
  std::fprintf(stderr, "swarm-spy: %llu messages in %s\n", static_cast<unsigned long long>(recorder.messages()),
               out.c_str());
  return 0;
}

// swarm-spy play: a recording's samples written back onto a domain at their recorded pace (times `rate`).
// Exit 2 for a file that is not a readable recording.
int playRecording(const dds::DdsOptions& options, const SpyArgs& a) {
  const std::string& file = a.play_file;
  const double rate = a.rate, wait_s = a.wait_s;
  std::unique_ptr<record::McapReader> reader;
  try {
    reader = std::make_unique<record::McapReader>(file);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "swarm-spy: %s\n", e.what());
    return 2;
  }
  const record::McapSummary& summary = reader->summary();
  if (!summary.complete) std::fprintf(stderr, "swarm-spy: %s: %s; playing what is there\n", file.c_str(), summary.problem.c_str());
  Publisher publisher(options);
  // Every writer first, and a moment for readers to match them: no sample goes out before they can take it.
  for (const auto& [id, c] : summary.channels) {
    if (!isSwarmTopic(c.topic) || c.message_encoding != "cdr") {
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
  const auto wall0 = SteadyClock::now();
  std::optional<std::uint64_t> first;
  std::uint64_t played = 0, refused = 0;
  reader->forEachMessage([&](const record::McapMessage& m) {
    if (g_stop) return;
    if (!first) first = m.log_time;
    const auto due = wall0 + std::chrono::duration_cast<SteadyClock::duration>(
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


// swarm-spy participants: which agent ids each participant's samples speak for, from the agents' topics.
int listParticipants(Spy& spy, const SpyArgs& a) {
  std::vector<std::unique_ptr<Stream>> streams;
  for (const char* t : {"swarm/control", "swarm/pose", "swarm/status", "swarm/path", "swarm/priority",
                        "swarm/trajectory"}) {
    streams.push_back(spy.open(t));
  }
  std::map<std::string, std::set<std::uint32_t>> spoke;  // by participant GUID prefix
  runFor(spy, a.discovery_s, [&] {
    for (auto& s : streams) s->take([&](Sample&& x) { spoke[x.writer].insert(x.agent_id); });
  });
  std::vector<ParticipantInfo> ps = spy.participants();
  for (ParticipantInfo& p : ps) {
    if (const auto it = spoke.find(p.guid); it != spoke.end()) p.speaks_for.assign(it->second.begin(), it->second.end());
  }
  std::cout << participantsTable(ps) << std::flush;
  return 0;
}

// swarm-spy topics: every topic with its endpoints and measured rate.
int listTopics(Spy& spy, const SpyArgs& a) {
  std::map<std::string, std::unique_ptr<Stream>> streams;
  std::map<std::string, RateMeter> meters;
  for (const std::string& t : swarmTopics()) streams[t] = spy.open(t, Reading::kLive);
  const double t0 = steadySeconds(SteadyClock::now());
  runFor(spy, a.discovery_s, [&] {
    for (auto& [name, s] : streams) {
      s->take([&, &n = name](Sample&& sample) {
        if (sample.arrival - t0 > kHistoryBurst) meters[n].add(sample.agent_id, sample.arrival, sample.bytes);
      });
    }
  });
  // Summed per-agent rates; a topic with too few samples for that gets its samples per second over the
  // window (one sample in it is a rate too).
  std::map<std::string, double> rates;
  for (const auto& [name, m] : meters) {
    const RateStats total = m.total();
    rates[name] = total.rate_hz > 0 ? total.rate_hz
                                    : static_cast<double>(total.count) / std::max(1e-3, a.discovery_s - kHistoryBurst);
  }
  std::cout << topicsTable(summarizeTopics(spy.endpoints(), rates)) << std::flush;
  return 0;
}

// swarm-spy info TOPIC: its endpoints with their QoS.
int showInfo(Spy& spy, const SpyArgs& a) {
  runFor(spy, a.discovery_s, [] {});
  std::cout << infoText(a.topic, spy.endpoints(), a.verbose) << std::flush;
  return 0;
}

// swarm-spy echo TOPIC: its samples as YAML or JSON lines, until --count, --timeout without one, or a signal.
int echoTopic(Spy& spy, const SpyArgs& a) {
  auto stream = spy.open(a.topic, Reading::kLatest);
  int printed = 0;
  bool no_such_field = false;
  auto last = SteadyClock::now();
  while (!g_stop && (!a.count || printed < *a.count)) {
    spy.wakeup().waitFor([] { return false; }, std::chrono::milliseconds(50));
    stream->take([&](Sample&& s) {
      if ((a.agent && s.agent_id != *a.agent) || (a.count && printed >= *a.count) || no_such_field) return;
      nlohmann::json value = a.full ? std::move(s.value) : summarized(s.value);
      if (!a.field.empty()) {
        const auto f = field(value, a.field);
        if (!f) {
          no_such_field = true;
          return;
        }
        value = *f;
      }
      if (a.json) {
        std::cout << value.dump() << "\n";
      } else {
        std::cout << toYaml(value) << "---\n";
      }
      ++printed;
      last = SteadyClock::now();
    });
    std::cout << std::flush;
    if (no_such_field) {
      std::fprintf(stderr, "swarm-spy: %s has no member '%s'\n", a.topic.c_str(), a.field.c_str());
      return 2;
    }
    if (secondsSince(last) > a.timeout_s) {
      std::fprintf(stderr, "swarm-spy: no %s sample%s for %.3g s\n", a.topic.c_str(),
                   a.agent ? (" of agent " + std::to_string(*a.agent)).c_str() : "", a.timeout_s);
      return 1;
    }
  }
  return 0;
}

// swarm-spy hz / bw TOPIC: its rate or bandwidth per agent, every --every seconds and at the end.
int measureTopic(Spy& spy, const SpyArgs& a) {
  auto stream = spy.open(a.topic, Reading::kLive);  // rates count live samples only
  const auto table = [&](const RateMeter& m) { return a.verb == Verb::kHz ? hzTable(m) : bwTable(m); };
  RateMeter meter;
  const auto t0 = SteadyClock::now();
  double next_print = a.every_s;
  runFor(spy, a.duration.value_or(1e12), [&] {
    stream->take([&](Sample&& s) {
      if ((!a.agent || s.agent_id == *a.agent) && s.arrival - steadySeconds(t0) > kHistoryBurst) {
        meter.add(s.agent_id, s.arrival, s.bytes);
      }
    });
    if (!a.duration && secondsSince(t0) >= next_print) {
      next_print += a.every_s;
      std::cout << table(meter) << "\n" << std::flush;
    }
  });
  std::cout << table(meter) << std::flush;
  return meter.total().count > 0 ? 0 : 1;
}

}  // namespace

int runSpy(const SpyArgs& a) {
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    dds::DdsOptions options = a.dds.finish();
    if (a.verb == Verb::kPlay) return playRecording(options, a);
    options.super_client = true;  // through a discovery server, learn every endpoint (not only our matches)
    Spy spy(options);
    switch (a.verb) {
      case Verb::kParticipants: return listParticipants(spy, a);
      case Verb::kTopics: return listTopics(spy, a);
      case Verb::kRecord: return recordMission(spy, options, a);
      case Verb::kInfo: return showInfo(spy, a);
      case Verb::kEcho: return echoTopic(spy, a);
      case Verb::kHz:
      case Verb::kBw: return measureTopic(spy, a);
      case Verb::kPlay: break;
    }
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "swarm-spy: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {  // not the input's fault (exit 2 is bad input only)
    std::fprintf(stderr, "swarm-spy: %s\n", e.what());
    return 1;
  }
}

}  // namespace swarm::spy
