// libFuzzer target: arbitrary bytes as a scenario file. The loader must either return a scenario that passed
// its validation or throw ScenarioError (which names the file and field); any other exception escapes and is
// a crash, as is anything the sanitizers flag or a hang (libFuzzer's -timeout).
#include <cstdint>
#include <string>

#include "common/scenario/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const swarm::Scenario sc = swarm::parseScenario(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
    (void)sc.obstacleDistance(sc.agents.front().start);
  } catch (const swarm::ScenarioError&) {
  }
  return 0;
}
