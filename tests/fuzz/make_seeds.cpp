// Writes the seed corpus of the sample fuzz targets: well-formed samples of every topic in CDR, for the
// scenario given (tests/fuzz/corpus/<topic>/ in the repository was made with forest-3). Usage:
//   fuzz_make_seeds SCENARIO OUT_DIR
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/fuzz/samples.hpp"

namespace {

template <class T>
void write(const std::filesystem::path& dir, const std::string& name, const T& sample) {
  std::filesystem::create_directories(dir);
  const std::vector<unsigned char> bytes = swarm::test::serialize(sample);
  std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                    static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

int main(int argc, char** argv) {
  using namespace swarm;
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_make_seeds SCENARIO OUT_DIR\n");
    return 2;
  }
  try {
    const Scenario sc = loadScenarioFile(argv[1]);
    const std::filesystem::path out = argv[2];
    const std::uint32_t a = sc.agents.front().id, b = sc.agents.back().id;
    write(out / "clock", "tick0", test::sampleClock(sc, 0));
    write(out / "clock", "tick120", test::sampleClock(sc, 120));
    write(out / "ground_truth", "flying", test::sampleGroundTruth(sc, a, 1.0));
    write(out / "lidar", "wall", test::sampleScan(sc, a, 3));
    write(out / "pose", "moving", test::samplePose(b, 7));
    write(out / "path", "zigzag", test::samplePath(b, 2));
    write(out / "priority", "request", test::samplePriority(b, a, 4));
    Priority heartbeat = test::samplePriority(b, 0, 5);
    heartbeat.kind(PRIORITY_HEARTBEAT);
    write(out / "priority", "heartbeat", heartbeat);
    write(out / "trajectory", "line", test::sampleTrajectory(b, 3));
    write(out / "control", "hover", test::sampleCommand(sc, a, 10));
    write(out / "control", "setpoint", test::sampleSetpointCommand(sc, a, 10));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", e.what());
    return 2;
  }
  return 0;
}
