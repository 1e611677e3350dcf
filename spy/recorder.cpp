#include "spy/recorder.hpp"

#include "idl/idl_text.hpp"

#ifndef SKYSWARM_COMMIT
#define SKYSWARM_COMMIT "unknown"
#endif

namespace swarm::spy {

const char* buildCommit() { return SKYSWARM_COMMIT; }

Recorder::Recorder(const std::string& path, const RecordingInfo& info)
    : writer_(path, "", std::string("skyswarm swarm-spy record ") + buildCommit()) {
  record::StringMap meta = {{"commit", buildCommit()},
                            {"qos_profile", info.qos_profile},
                            {"domain", std::to_string(info.domain)},
                            {"recorder", "swarm-spy record"}};
  for (const auto& [k, v] : info.mission) meta.emplace(k, v);
  writer_.addMetadata({"skyswarm", meta});
  if (!info.scenario_yaml.empty()) {
    record::McapAttachment a;
    a.name = info.scenario_name.empty() ? "scenario.yaml" : info.scenario_name;
    a.media_type = "application/yaml";
    a.data.assign(info.scenario_yaml.begin(), info.scenario_yaml.end());
    writer_.attach(a);
  }
}

void Recorder::add(const std::string& topic, const Stream& stream, const Sample& sample,
                   std::uint64_t arrival_system_ns) {
  const std::string type = stream.typeName();
  auto schema = schemas_.find(type);
  if (schema == schemas_.end()) schema = schemas_.emplace(type, writer_.addSchema(type, "omgidl", kIdlText)).first;
  const auto key = std::make_tuple(topic, sample.agent_id, sample.writer);
  auto channel = channels_.find(key);
  if (channel == channels_.end()) {
    const std::string partition = stream.perAgent() ? "agent-" + std::to_string(sample.agent_id) : "";
    channel = channels_
                  .emplace(key, writer_.addChannel(schema->second, topic, "cdr",
                                                   {{"agent_id", std::to_string(sample.agent_id)},
                                                    {"partition", partition},
                                                    {"writer", sample.writer}}))
                  .first;
  }
  record::McapMessage m;
  m.channel_id = channel->second;
  m.sequence = ++sequence_[m.channel_id];
  m.log_time = arrival_system_ns;
  m.publish_time = sample.source_ns > 0 ? static_cast<std::uint64_t>(sample.source_ns) : arrival_system_ns;
  m.data = sample.cdr;
  writer_.write(m);
}

void Recorder::close() { writer_.close(); }

}  // namespace swarm::spy
