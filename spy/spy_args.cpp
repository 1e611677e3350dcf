#include "spy/spy_args.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>

#include "spy/spy_node.hpp"

namespace swarm::spy {

ParsedSpyArgs parseSpyArgs(int argc, char** argv) {
  CLI::App app("swarm-spy: inspect a running skyswarm (participants, topics, echo, hz, bw, info)");
  app.require_subcommand(1);
  // The common options work before the verb and after it, as in `ros2 topic list --...`.
  app.fallthrough();
  SpyArgs a;
  a.dds.addTo(app);

  auto* participants =
      app.add_subcommand("participants", "every process on the domain, with role, host, pid and liveness");
  participants->add_option("--duration", a.discovery_s, "listen this long before printing [s]")
      ->check(CLI::PositiveNumber);

  auto* topics = app.add_subcommand("topics", "every topic: type, writers, readers and measured rate");
  topics->add_option("--duration", a.discovery_s, "listen and measure this long [s]")->check(CLI::PositiveNumber);

  auto* echo = app.add_subcommand("echo", "print samples of a topic");
  echo->add_option("topic", a.topic, "e.g. swarm/pose")->required();
  echo->add_option("--agent", a.agent, "only this agent_id");
  echo->add_option("--count", a.count, "stop after this many samples")->check(CLI::PositiveNumber);
  echo->add_option("--timeout", a.timeout_s, "exit 1 when no sample arrives for this long [s]")
      ->check(CLI::PositiveNumber);
  echo->add_flag("--json", a.json, "one JSON object per line");
  echo->add_option("--field", a.field, "print only this member (dotted path, e.g. position.x or waypoints.0)");
  echo->add_flag("--full", a.full, "print long arrays (lidar ranges and points) whole, not summarised");

  auto* hz = app.add_subcommand("hz", "rate of a topic, per agent and in total");
  auto* bw = app.add_subcommand("bw", "bandwidth of a topic, per agent and in total");
  for (CLI::App* c : {hz, bw}) {
    c->add_option("topic", a.topic, "e.g. swarm/pose")->required();
    c->add_option("--agent", a.agent, "only this agent_id");
    c->add_option("--duration", a.duration, "stop after this long (default: until Ctrl-C) [s]")
        ->check(CLI::PositiveNumber);
    c->add_option("--every", a.every_s, "print the table this often [s]")->check(CLI::PositiveNumber);
  }

  auto* info = app.add_subcommand("info", "every endpoint of a topic with its QoS");
  info->add_option("topic", a.topic, "e.g. swarm/pose")->required();
  info->add_flag("-v,--verbose", a.verbose, "with GUIDs and locators");
  info->add_option("--duration", a.discovery_s, "listen this long before printing [s]")->check(CLI::PositiveNumber);

  auto* record =
      app.add_subcommand("record", "write every topic (or --topics) to an MCAP file until Ctrl-C or --duration");
  record->add_option("--out", a.out, "the MCAP file (replaced)");
  record->add_option("--topics", a.record_topics, "only these topics (default: every swarm topic)");
  record->add_flag("--no-scans", a.no_scans, "leave swarm/lidar out (most of a recording's size)");
  record->add_option("--duration", a.duration, "stop after this long [s]")->check(CLI::PositiveNumber);
  record->add_option("--scenario", a.scenario_file,
                     "attach this scenario file, or a shipped scenario by name (what swarm-agent --replay needs)");
  record->add_option("--meta", a.meta,
                     "KEY=VALUE into the recording's skyswarm metadata (swarm-launch: clock, command, references)");

  auto* play = app.add_subcommand("play", "write a recording's samples back onto the domain at their recorded pace");
  play->add_option("file", a.play_file, "an MCAP recording (swarm-spy record, swarm-launch --record)")
      ->required()
      ->check(CLI::ExistingFile);
  play->add_option("--rate", a.rate, "times the recorded pace")->check(CLI::PositiveNumber);
  play->add_option("--wait", a.wait_s, "before the first sample and after the last, for readers to match [s]")
      ->check(CLI::NonNegativeNumber);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return {std::nullopt, app.exit(e) == 0 ? 0 : 2};
  }
  const std::pair<CLI::App*, Verb> verbs[] = {{participants, Verb::kParticipants}, {topics, Verb::kTopics},
                                              {echo, Verb::kEcho},                 {hz, Verb::kHz},
                                              {bw, Verb::kBw},                     {info, Verb::kInfo},
                                              {record, Verb::kRecord},             {play, Verb::kPlay}};
  for (const auto& [command, verb] : verbs) {
    if (*command) a.verb = verb;
  }
  std::string unknown = a.topic;
  for (const std::string& t : a.record_topics) {
    if (!isSwarmTopic(t)) unknown = t;
  }
  if (!unknown.empty() && !isSwarmTopic(unknown)) {
    std::string known;
    for (const std::string& t : swarmTopics()) known += " " + t;
    std::fprintf(stderr, "swarm-spy: unknown topic '%s'; the swarm's topics:%s\n", unknown.c_str(), known.c_str());
    return {std::nullopt, 2};
  }
  return {std::move(a), 0};
}

}  // namespace swarm::spy
