#include "agent/replay/replay.hpp"

#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>
#include <vector>

#include "agent/node/own_samples.hpp"
#include "agent/node/tick_barrier.hpp"
#include "agent/replay/tick_dump.hpp"
#include "common/dds/topics.hpp"
#include "common/record/mcap.hpp"
#include "common/scenario/scenario.hpp"
#include "spy/idl_json.hpp"

namespace swarm::agent {
namespace {

using record::McapChannel;
using record::McapMessage;
using record::McapReader;

// `over` laid onto `base`, mapping by mapping (a key `over` names replaces that key only).
void merge(YAML::Node base, const YAML::Node& over) {
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsMap() && base[key] && base[key].IsMap()) {
      merge(base[key], kv.second);
    } else {
      base[key] = kv.second;
    }
  }
}

// The recorded scenario with `planner` (a YAML mapping, or a file holding one) laid over its planner section.
Scenario recordedScenario(const std::string& file, const std::string& yaml, const std::string& planner) {
  const std::string source = file + " (attachment scenario.yaml)";
  if (planner.empty()) return parseScenario(yaml, source);
  std::string text = planner;
  if (std::ifstream in(planner); in) text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  YAML::Node over;
  try {
    over = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError("--planner " + planner, e.mark.line + 1, "", std::string("not YAML: ") + e.what());
  }
  if (!over.IsMap())
    throw ScenarioError("--planner " + planner, 0, "", "expected a mapping such as \"{lambda_c: 10}\"");
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source, e.mark.line + 1, "", std::string("not YAML: ") + e.what());
  }
  if (!root["planner"]) root["planner"] = YAML::Node(YAML::NodeType::Map);
  try {
    merge(root["planner"], over);
  } catch (const YAML::Exception& e) {  // a key that is not a plain name
    throw ScenarioError("--planner " + planner, e.mark.line + 1, "",
                        std::string("not a mapping of names: ") + e.what());
  }
  YAML::Emitter out;
  out << root;
  return parseScenario(out.c_str(), source + " with --planner " + planner);
}

// The first field where two JSON trees differ: its path and both values; nullopt when they are equal.
std::optional<std::tuple<std::string, std::string, std::string>> firstDifference(const nlohmann::json& a,
                                                                                 const nlohmann::json& b,
                                                                                 const std::string& path = "") {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      const std::string p = path.empty() ? it.key() : path + "." + it.key();
      if (!b.contains(it.key())) return std::make_tuple(p, it.value().dump(), std::string("(none)"));
      if (auto d = firstDifference(it.value(), b.at(it.key()), p)) return d;
    }
    return std::nullopt;
  }
  if (a.is_array() && b.is_array()) {
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      if (auto d = firstDifference(a[i], b[i], path + "[" + std::to_string(i) + "]")) return d;
    }
    if (a.size() != b.size()) {
      return std::make_tuple(path + ".size()", std::to_string(a.size()), std::to_string(b.size()));
    }
    return std::nullopt;
  }
  if (a == b) return std::nullopt;
  return std::make_tuple(path, a.dump(), b.dump());
}

// Which sample of its topic a sample is: commands and poses by sequence number, plans by version.
std::uint64_t keyOf(const ControlCommand& s) { return s.header().seq(); }
std::uint64_t keyOf(const Pose& s) { return s.header().seq(); }
std::uint64_t keyOf(const Path& s) { return s.version(); }
std::uint64_t keyOf(const Priority& s) { return s.version(); }
std::uint64_t keyOf(const Trajectory& s) { return s.version(); }

template <class T>
nlohmann::json decodeJson(const std::vector<std::uint8_t>& cdr) {
  T sample;
  if (!dds::fromCdr(cdr, sample)) return nlohmann::json("(bytes that do not decode)");
  return spy::toJson(sample);
}
template <class T>
std::uint64_t decodeKey(const std::vector<std::uint8_t>& cdr) {
  T sample;
  return dds::fromCdr(cdr, sample) ? keyOf(sample) : 0;
}

// One sample of K's, recorded or replayed.
struct Numbered {
  std::uint64_t key;
  std::uint64_t tick;  // replayed: the tick it answered
  double time;
  std::vector<std::uint8_t> cdr;
};

// K's samples on one topic: the recorded ones and the replayed ones, matched by sequence number or version.
// A replayed sample the recording lacks while it holds later ones was not received by the recorder (one that
// started after the agent did, say): counted, not compared. A recorded one the replay skipped is a divergence.
class TopicMatch {
 public:
  template <class T>
  static TopicMatch of(std::string topic) {
    TopicMatch m;
    m.topic_ = std::move(topic);
    m.json_ = &decodeJson<T>;
    m.key_ = &decodeKey<T>;
    return m;
  }
  void recorded(std::vector<std::uint8_t> cdr) {
    const std::uint64_t key = key_(cdr);
    recorded_.push_back({key, 0, 0.0, std::move(cdr)});
  }
  template <class T>
  void replayed(std::uint64_t tick, double time, T& sample) {
    replayed_.push_back({keyOf(sample), tick, time, dds::toCdr(sample)});
  }
  // Matches what both sides hold; the first pair that differs is a divergence.
  std::optional<Divergence> match(std::uint64_t& matched, std::uint64_t& unrecorded) {
    while (!recorded_.empty() && !replayed_.empty()) {
      const Numbered& rec = recorded_.front();
      const Numbered& rep = replayed_.front();
      if (rep.key < rec.key) {
        ++unrecorded;
        replayed_.pop_front();
        continue;
      }
      if (rec.key < rep.key) {
        return Divergence{rep.tick,
                          rep.time,
                          topic_,
                          "(not replayed)",
                          json_(rec.cdr).dump(),
                          "the next one: " + json_(rep.cdr).dump()};
      }
      if (rep.cdr != rec.cdr) {
        Divergence d{rep.tick, rep.time, topic_, "", "", ""};
        if (auto diff = firstDifference(json_(rec.cdr), json_(rep.cdr))) {
          std::tie(d.field, d.recorded, d.replayed) = *diff;
        } else {
          d.field = "(bytes)";  // the same values, other bytes
        }
        return d;
      }
      ++matched;
      recorded_.pop_front();
      replayed_.pop_front();
    }
    return std::nullopt;
  }
  // At the end: what one side has and the other never got. Replayed samples after `last_tick` (the recording
  // ended before K's answer to them was received) are not a divergence.
  std::optional<Divergence> leftover(std::uint64_t last_tick) const {
    if (!replayed_.empty() && replayed_.front().tick <= last_tick) {
      const Numbered& r = replayed_.front();
      return Divergence{r.tick, r.time, topic_, "(not in the recording)", "nothing", json_(r.cdr).dump()};
    }
    if (!recorded_.empty()) {
      return Divergence{last_tick, 0.0, topic_, "(not replayed)", json_(recorded_.front().cdr).dump(), "nothing"};
    }
    return std::nullopt;
  }

 private:
  std::string topic_;
  nlohmann::json (*json_)(const std::vector<std::uint8_t>&) = nullptr;
  std::uint64_t (*key_)(const std::vector<std::uint8_t>&) = nullptr;
  std::deque<Numbered> recorded_, replayed_;
};

template <class T>
bool decode(const McapMessage& m, T& out) {
  return dds::fromCdr(m.data, out);
}

AgentCore::CommandMode commandModeOf(const std::string& name, const std::string& file) {
  if (const auto mode = AgentCore::commandModeNamed(name)) return *mode;
  throw ReplayInputError(file + ": metadata skyswarm.command: unknown command mode \"" + name + "\"");
}

// The recording opened: its scenario (with --planner laid over) and how the agents were run.
struct Recording {
  std::unique_ptr<McapReader> reader;
  Scenario sc;
  std::string command_name;  // metadata skyswarm.command ("" when absent)
};

Recording openRecording(const std::string& file, const ReplayOptions& options) {
  Recording r;
  try {
    r.reader = std::make_unique<McapReader>(file);
  } catch (const std::exception& e) {
    throw ReplayInputError(file + ": not a readable recording: " + e.what());
  }
  const record::McapSummary& summary = r.reader->summary();
  if (!summary.complete) spdlog::warn("{}: {}; replaying what is there", file, summary.problem);
  const record::McapAttachment* attached = nullptr;
  for (const record::McapAttachment& a : summary.attachments) {
    if (a.name == "scenario.yaml") attached = &a;
  }
  if (attached == nullptr) {
    throw ReplayInputError(file +
                           ": no scenario.yaml attachment (record with swarm-launch --record, or swarm-spy record "
                           "--scenario FILE)");
  }
  r.sc = recordedScenario(file, std::string(attached->data.begin(), attached->data.end()), options.planner);
  if (r.sc.findAgent(options.id) == nullptr) {
    throw ReplayInputError(file + ": the recorded scenario has no agent " + std::to_string(options.id));
  }
  for (const record::McapMetadata& m : summary.metadata) {
    if (m.name != "skyswarm") continue;
    if (auto it = m.metadata.find("command"); it != m.metadata.end()) r.command_name = it->second;
    if (auto it = m.metadata.find("references"); it != m.metadata.end() && !it->second.empty() && !options.reference) {
      spdlog::warn("{}: the recorded agents flew reference files ({}): without --reference the replay plans instead",
                   file, it->second);
    }
  }
  return r;
}

// What a channel is to the replay of agent K.
struct ChannelRole {
  std::string topic;
  std::uint32_t agent = 0;
  std::string writer;
  bool own_output = false;  // one of K's samples, to compare
  bool input = false;       // fed to the barrier
};

// The channels by topic and agent, and K's swarm/control channels in the order the recorder made them.
struct Channels {
  std::map<std::uint16_t, ChannelRole> roles;
  std::vector<std::uint16_t> commands;
  // A message's channel (one the summary does not list is nobody's: ignored).
  const ChannelRole& of(std::uint16_t cid) const {
    static const ChannelRole kNone;
    const auto it = roles.find(cid);
    return it == roles.end() ? kNone : it->second;
  }
};

Channels channelsOf(const record::McapSummary& summary, std::uint32_t id, const std::string& file) {
  Channels out;
  for (const auto& [cid, ch] : summary.channels) {
    ChannelRole r;
    r.topic = ch.topic;
    if (auto it = ch.metadata.find("agent_id"); it != ch.metadata.end()) {
      try {
        r.agent = static_cast<std::uint32_t>(std::stoul(it->second));
      } catch (const std::exception&) {
        throw ReplayInputError(file + ": channel " + std::to_string(cid) + " (" + ch.topic + "): agent_id \"" +
                               it->second + "\" is not a number");
      }
    }
    if (auto w = ch.metadata.find("writer"); w != ch.metadata.end()) r.writer = w->second;
    if (r.agent == id && r.topic == "swarm/control") out.commands.push_back(cid);
    out.roles[cid] = r;
  }
  if (out.commands.empty()) {
    throw ReplayInputError(file + ": agent " + std::to_string(id) + " sent no swarm/control sample in this recording");
  }
  return out;
}

// What one of K's command channels says: its first command's number and, for the first ticks, the newest
// command number per tick.
struct CommandChannel {
  std::uint64_t first_seq = 0;
  bool restarted = false;                           // a restarted process: see firstPass
  std::map<std::uint64_t, std::uint64_t> last_seq;  // by tick, up to the first running one
};

// A first pass over the file: the waiting phase's tick, the first running tick and the clock mode, and K's
// command channels.
struct FirstPass {
  std::optional<std::uint64_t> first_running, waiting_tick;
  bool lockstep = true;
  std::map<std::uint16_t, CommandChannel> commands;
};

FirstPass firstPass(McapReader& reader, const Channels& channels, std::uint32_t id) {
  FirstPass out;
  const auto look = [&](const McapMessage& m) {
    const ChannelRole& r = channels.of(m.channel_id);
    if (r.topic == "swarm/clock" && !out.first_running) {
      Clock c;
      if (!decode(m, c)) return;
      if (c.phase() == PHASE_WAITING) out.waiting_tick = c.tick();
      if (c.phase() == PHASE_RUNNING) {
        out.first_running = c.tick();
        out.lockstep = c.mode() == CLOCK_MODE_LOCKSTEP;
      }
    } else if (r.agent == id && r.topic == "swarm/control") {
      ControlCommand c;
      if (!decode(m, c)) return;
      CommandChannel& ch = out.commands[m.channel_id];
      if (ch.first_seq == 0) ch.first_seq = c.header().seq();
      // A first process announces at most one pose per command; a restarted one numbers its poses after its
      // previous process's, with a gap (kRestartGap), from its first command on.
      ch.restarted = ch.restarted || c.pose_seq() > c.header().seq();
      if (!out.first_running || c.tick() <= *out.first_running + 1000) {
        ch.last_seq[c.tick()] = std::max<std::uint64_t>(ch.last_seq[c.tick()], c.header().seq());
      }
    }
  };
  try {
    reader.forEachMessage(look);
  } catch (const std::runtime_error& e) {  // a corrupt chunk: the file's fault
    throw ReplayInputError(e.what());
  }
  return out;
}

// K's own samples count from its first process only: the writer whose command channel the recorder made first,
// and the participants that process made anew later (AgentLink::reconnect: their commands continue its
// numbering, where a new process starts at 1). Marks each channel's role; returns what that process's commands
// say, and in `note` that a later process is not replayed.
CommandChannel firstProcess(Channels& channels, const FirstPass& pass, std::uint32_t id, std::string& note) {
  std::set<std::string> own_writers = {channels.roles.at(channels.commands.front()).writer};
  std::size_t processes = 1;
  for (std::size_t i = 1; i < channels.commands.size(); ++i) {
    const auto ch = pass.commands.find(channels.commands[i]);
    if (ch == pass.commands.end() || ch->second.first_seq <= 1) ++processes;
    if (processes == 1) own_writers.insert(channels.roles.at(channels.commands[i]).writer);
  }
  if (processes > 1) {
    note = "agent " + std::to_string(id) + " ran as " + std::to_string(processes) +
           " processes in this recording; only the first one is replayed";
  }
  CommandChannel own;
  for (const std::uint16_t cid : channels.commands) {
    const auto ch = pass.commands.find(cid);
    if (own_writers.count(channels.roles.at(cid).writer) == 0 || ch == pass.commands.end()) continue;
    own.restarted = own.restarted || ch->second.restarted;
    for (const auto& [tick, seq] : ch->second.last_seq) own.last_seq[tick] = std::max(own.last_seq[tick], seq);
  }
  const std::set<std::string> outputs = {"swarm/control",  "swarm/pose",       "swarm/path",
                                         "swarm/priority", "swarm/trajectory", "swarm/status"};
  for (auto& [cid, r] : channels.roles) {
    if (r.agent == id && outputs.count(r.topic) > 0) {
      r.own_output = own_writers.count(r.writer) > 0;
    } else {
      r.input = r.topic == "swarm/clock" ||
                (r.agent == id && (r.topic == "swarm/ground_truth" || r.topic == "swarm/lidar")) ||
                (r.agent != id && (r.topic == "swarm/pose" || r.topic == "swarm/path" ||
                                   r.topic == "swarm/trajectory" || r.topic == "swarm/priority"));
    }
  }
  return own;
}

// How many waiting ticks K's first process answered. Commands are numbered from 1 per process: the one that
// answered the first running tick says how many waiting ticks were answered before it, even when the recorder
// missed those. (The first running tick is the waiting phase's or the next one.) Where the recorder missed that
// one too: in lockstep every running tick is answered once, so a later command's number, less the ticks between,
// is its number; in realtime the agent may have skipped ticks, and its first command for a later tick is taken
// (the realtime replay is not exact).
std::uint64_t waitingAnswers(const std::string& file, std::uint32_t id, const Scenario& sc, const FirstPass& pass,
                             const CommandChannel& own) {
  if (!pass.first_running) throw ReplayInputError(file + ": the recording holds no running tick of the mission");
  if (!pass.waiting_tick) {
    throw ReplayInputError(file + ": the recording starts after the mission did; replay needs it from its first tick");
  }
  std::uint64_t first_running_seq = 0;
  if (auto it = own.last_seq.find(*pass.first_running); it != own.last_seq.end()) {
    first_running_seq = it->second;
  } else if (auto later = own.last_seq.upper_bound(*pass.first_running); later != own.last_seq.end()) {
    const std::uint64_t between = later->first - *pass.first_running;
    if (!pass.lockstep) {
      first_running_seq = later->second;
    } else if (later->second > between) {
      first_running_seq = later->second - between;
    }
  }
  if (first_running_seq == 0) {
    throw ReplayInputError(file + ": agent " + std::to_string(id) + "'s answer to the first running tick (" +
                           std::to_string(*pass.first_running) + ") is not in the recording");
  }
  // The world repeats the waiting tick every 0.2 s until every agent has joined (start_timeout_s).
  const std::uint64_t answers = first_running_seq - 1;
  if (static_cast<double>(answers) > 10.0 * std::max(60.0, sc.world.start_timeout_s) / 0.2) {
    throw ReplayInputError(file + ": agent " + std::to_string(id) + "'s first running command is numbered " +
                           std::to_string(first_running_seq) +
                           ": more waiting-phase answers than the world can ask for");
  }
  return answers;
}

// The second pass: K's inputs fed to its barrier in file order, a fresh core stepped with every tick it hands
// over, and every answer compared with the recorded one.
class ReplayRun {
 public:
  ReplayRun(const std::string& file, const Recording& rec, const ReplayOptions& options, const Channels& channels,
            bool restarted, std::uint64_t waiting_answers, ReplayResult& result)
      : file_(file),
        id_(options.id),
        options_(options),
        channels_(channels),
        waiting_answers_(waiting_answers),
        result_(result),
        core_(rec.sc, options.id, options.reference),
        barrier_(options.id, rec.sc,
                 [this](const std::string& why) {
                   if (++rejected_ <= 10) spdlog::warn("recorded sample rejected (as the live agent did): {}", why);
                 }),
        samples_(options.id, rec.sc.vehicle.rotor_speed_max) {
    core_.commandMode(options.command_given ? options.command : commandModeOf(rec.command_name, file));
    core_.keepPlannerInternals(options.dump_time.has_value());
    if (!restarted) barrier_.firstProcess();
    match_.emplace("swarm/control", TopicMatch::of<ControlCommand>("swarm/control"));
    match_.emplace("swarm/pose", TopicMatch::of<Pose>("swarm/pose"));
    match_.emplace("swarm/path", TopicMatch::of<Path>("swarm/path"));
    match_.emplace("swarm/priority", TopicMatch::of<Priority>("swarm/priority"));
    match_.emplace("swarm/trajectory", TopicMatch::of<Trajectory>("swarm/trajectory"));
  }

  void message(const McapMessage& m) {
    if (result_.divergence) return;
    const ChannelRole& r = channels_.of(m.channel_id);
    if (r.own_output) {
      recorded(r, m);
    } else if (r.input && feed(r, m) && result_.lockstep) {
      handTicks();
    }
  }

  // After the last message: the ticks still complete, what one side has and the other never got, where the
  // inputs ran out.
  void finish() {
    if (!result_.divergence) handTicks();
    compare();
    if (!result_.divergence) {
      TickInput in;
      TickBarrier::Lack lack;
      if (barrier_.next(in, lack) == TickBarrier::Result::kWaiting && !lack.why.empty()) {  // (handTicks took the rest)
        result_.stalled =
            "the recording ends with tick " + std::to_string(barrier_.waitingTick()) + " waiting for " + lack.why;
      }
    }
    if (!result_.divergence) {
      for (const auto& [topic, m] : match_) {
        if (auto d = m.leftover(last_recorded_command_)) {
          if (!result_.divergence || d->tick < result_.divergence->tick) result_.divergence = d;
        }
      }
    }
    if (options_.dump_time && !result_.dumped) {
      spdlog::warn("--dump-tick {}: the planner did not run at or after that time before the replay ended",
                   *options_.dump_time);
    }
  }

 private:
  // One of K's recorded samples, to be compared. Realtime: the live agent acted on the newest tick when it got
  // to it, so the clocks up to the tick K answered go to the barrier only when K's answer comes in the file.
  void recorded(const ChannelRole& r, const McapMessage& m) {
    if (r.topic == "swarm/status") return;
    match_.at(r.topic).recorded(m.data);
    if (r.topic == "swarm/control") {
      ControlCommand c;
      if (decode(m, c)) {
        last_recorded_command_ = std::max(last_recorded_command_, c.tick());
        if (!result_.lockstep) {
          while (!held_clocks_.empty() && held_clocks_.front().tick() <= c.tick()) {
            clock(held_clocks_.front());
            held_clocks_.pop_front();
          }
          handTicks();
        }
      }
    }
    compare();
  }

  void clock(const Clock& c) {
    if (barrier_.clock(c) && c.phase() == PHASE_WAITING) waiting_clock_ = c;
  }

  // One of K's inputs to its barrier; false when it does not decode or is held back (a realtime clock).
  bool feed(const ChannelRole& r, const McapMessage& m) {
    if (r.topic == "swarm/clock") {
      Clock c;
      if (!decode(m, c)) return false;
      // The end: the live agent stopped here, after answering every tick before it (lockstep). The file may
      // hold a peer's last samples after it, so the ticks before are still handed over as they complete.
      if (c.phase() == PHASE_ENDED) return false;
      if (!result_.lockstep) {
        held_clocks_.push_back(std::move(c));
        return false;
      }
      clock(c);
      return true;
    }
    return feedAs<GroundTruth>(r, "swarm/ground_truth", m, &TickBarrier::groundTruth) ||
           feedAs<LidarScan>(r, "swarm/lidar", m, &TickBarrier::scan) ||
           feedAs<Pose>(r, "swarm/pose", m, &TickBarrier::pose) ||
           feedAs<Path>(r, "swarm/path", m, &TickBarrier::path) ||
           feedAs<Trajectory>(r, "swarm/trajectory", m, &TickBarrier::trajectory) ||
           feedAs<Priority>(r, "swarm/priority", m, &TickBarrier::priority);
  }
  template <class T>
  bool feedAs(const ChannelRole& r, const char* topic, const McapMessage& m, bool (TickBarrier::*to)(const T&)) {
    if (r.topic != topic) return false;
    T sample;
    if (!decode(m, sample)) return false;
    (barrier_.*to)(sample);
    return true;
  }

  // Steps the core with one tick and files its answer for comparison.
  void answer(const TickInput& in) {
    if (first_) {
      first_ = false;
      if (const auto& previous = barrier_.previousProcess()) samples_.continueAfter(*previous);
    }
    TickOutput o = core_.step(in);
    ++result_.ticks;
    if (options_.dump_time && !result_.dumped && in.running && in.time >= *options_.dump_time - 1e-9) {
      if (auto j = dumpTick(core_, in)) {
        std::ofstream f(options_.dump_file);
        f << j->dump(1) << "\n";
        if (!f) throw std::runtime_error("--dump-tick: could not write " + options_.dump_file);
        result_.dumped = true;
        result_.dump_tick = in.tick;
      }
    }
    const auto put = [&](const char* topic, auto sample) { match_.at(topic).replayed(in.tick, in.time, sample); };
    bool fault = false;
    const auto send = [&](const auto& sample) {
      using S = std::decay_t<decltype(sample)>;
      if constexpr (!std::is_same_v<S, Status>) put(dds::TopicTraits<S>::kTopic, sample);
      return true;  // a status is numbered as sent; CPU times are not compared
    };
    const auto no_counters = [] { return OwnSamples::Counters{}; };
    put("swarm/control", samples_.answer(in, o, send, no_counters, fault));
  }

  void compare() {
    for (auto& [topic, m] : match_) {
      std::uint64_t& n = result_.matched[topic];
      if (auto d = m.match(n, result_.unrecorded)) {
        if (!result_.divergence || d->tick < result_.divergence->tick) result_.divergence = d;
      }
    }
  }

  // Steps the core with every tick the barrier hands over.
  void handTicks() {
    TickInput in;
    TickBarrier::Lack lack;
    for (TickBarrier::Result got; (got = barrier_.next(in, lack)) != TickBarrier::Result::kWaiting;) {
      if (got == TickBarrier::Result::kEnded) break;  // not fed: cannot happen
      if (!in.running) {
        waiting_ = in;
        continue;
      }
      if (!running_seen_) {
        running_seen_ = true;
        answerWaitingPhase(in);
      }
      answer(in);
      compare();
      if (result_.divergence) break;
    }
  }

  // The barrier hands a waiting tick only while it is the newest clock, so which ones the live agent answered
  // depended on arrival times. Its answers depend on nothing but the tick and the own state: the waiting tick,
  // as often as K answered it.
  void answerWaitingPhase(const TickInput& first_running) {
    if (!waiting_ && waiting_clock_ && waiting_answers_ > 0) {
      TickInput w;
      w.tick = waiting_clock_->tick();
      w.time = waiting_clock_->header().stamp();
      w.dt = waiting_clock_->dt();
      w.lockstep = waiting_clock_->mode() == CLOCK_MODE_LOCKSTEP;
      w.running = false;
      w.continue_after = first_running.continue_after;
      if (const auto state = barrier_.groundTruthAt(w.time)) {
        w.own = *state;
        waiting_ = w;
      }
    }
    if (waiting_answers_ > 0 && !waiting_) {
      throw ReplayInputError(file_ + ": agent " + std::to_string(id_) +
                             "'s ground truth of the waiting phase is not in the recording");
    }
    for (std::uint64_t i = 0; i < waiting_answers_; ++i) answer(*waiting_);
  }

  const std::string& file_;
  const std::uint32_t id_;
  const ReplayOptions& options_;
  const Channels& channels_;
  const std::uint64_t waiting_answers_;
  ReplayResult& result_;
  std::uint64_t rejected_ = 0;
  AgentCore core_;
  TickBarrier barrier_;
  OwnSamples samples_;
  std::map<std::string, TopicMatch> match_;
  std::uint64_t last_recorded_command_ = 0;
  std::optional<TickInput> waiting_;    // the newest waiting-phase tick handed over
  std::optional<Clock> waiting_clock_;  // the newest waiting-phase clock
  bool running_seen_ = false, first_ = true;
  std::deque<Clock> held_clocks_;  // realtime: clocks not yet handed to the barrier
};

}  // namespace

ReplayResult replayAgent(const std::string& file, const ReplayOptions& options) {
  const Recording rec = openRecording(file, options);
  Channels channels = channelsOf(rec.reader->summary(), options.id, file);
  const FirstPass pass = firstPass(*rec.reader, channels, options.id);
  ReplayResult result;
  result.lockstep = pass.lockstep;
  const CommandChannel own = firstProcess(channels, pass, options.id, result.note);
  const std::uint64_t waiting_answers = waitingAnswers(file, options.id, rec.sc, pass, own);
  if (!result.lockstep) {
    spdlog::warn(
        "{}: a realtime recording: the agent took the newest samples as they arrived, which the file does not "
        "say; the replay is not exact",
        file);
  }
  ReplayRun run(file, rec, options, channels, own.restarted, waiting_answers, result);
  try {
    rec.reader->forEachMessage([&](const McapMessage& m) { run.message(m); });
  } catch (const std::runtime_error& e) {  // a corrupt chunk (a ReplayInputError is one too)
    throw ReplayInputError(e.what());
  }
  run.finish();
  return result;
}

}  // namespace swarm::agent
