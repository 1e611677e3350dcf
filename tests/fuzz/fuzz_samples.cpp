// libFuzzer target: arbitrary bytes as one received sample of topic SKYSWARM_FUZZ_TOPIC, decoded by the
// generated type support exactly as a reader decodes it, then through every consumer of that sample: the
// agent's checks and conversions (agent/node/sample_checks), the world's command check, and the spy's JSON
// view. An accepted sample is also used as the agent uses it (a trajectory is evaluated over its span).
// Anything the sanitizers flag, an escaping exception, or a check that accepts a non-finite value is a crash.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "agent/node/sample_checks.hpp"
#include "common/scenario/scenario.hpp"
#include "simulator/core/command_check.hpp"
#include "spy/idl_json.hpp"
#include "tests/fuzz/samples.hpp"

namespace {

using namespace swarm;

const Scenario& scenario() {
  static const Scenario sc = loadScenarioFile(SKYSWARM_FUZZ_SCENARIO);
  return sc;
}

void require(bool ok) {
  if (!ok) std::abort();
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

template <class T>
bool decode(const std::uint8_t* data, std::size_t size, T& out) {
  if (!test::deserialize(data, size, out)) return false;
  (void)spy::toJson(out).dump();  // the spy shows whatever decodes
  return true;
}

[[maybe_unused]] void use(const planning::SharedTrajectory& t) {
  const UniformBSpline& s = t.spline;
  const double t0 = s.startTime(), t1 = s.endTime();
  require(std::isfinite(t0) && std::isfinite(t1));
  for (int i = 0; i <= 8; ++i) require(finite(s.evaluate(t0 + (t1 - t0) * i / 8.0)));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  [[maybe_unused]] static const agent::SampleLimits l = agent::limitsOf(scenario());
#if SKYSWARM_FUZZ_TOPIC == 0
  Clock c;
  if (decode(data, size, c)) (void)agent::checkClock(c, l);
#elif SKYSWARM_FUZZ_TOPIC == 1
  GroundTruth g;
  agent::OwnState s;
  if (decode(data, size, g) && agent::checkGroundTruth(g, l, s).empty()) {
    require(finite(s.position) && finite(s.velocity) && std::isfinite(s.stamp) && s.orientation.coeffs().allFinite());
  }
#elif SKYSWARM_FUZZ_TOPIC == 2
  LidarScan scan;
  LidarScanData out;
  if (decode(data, size, scan) && agent::checkScan(scan, l, out).empty()) {
    require(out.ranges.size() == static_cast<std::size_t>(out.channels) * out.azimuth_count);
    for (const Eigen::Vector3f& p : out.points) require(p.allFinite());
  }
#elif SKYSWARM_FUZZ_TOPIC == 3
  Pose p;
  agent::PoseSample out;
  if (decode(data, size, p) && agent::checkPose(p, out).empty()) require(finite(out.position));
#elif SKYSWARM_FUZZ_TOPIC == 4
  Path p;
  planning::SharedPath out;
  if (decode(data, size, p) && agent::checkPath(p, out).empty()) {
    require(!out.waypoints.empty());
    for (const Eigen::Vector3d& w : out.waypoints) require(finite(w));
  }
#elif SKYSWARM_FUZZ_TOPIC == 5
  Priority m;
  planning::PriorityMessage out;
  const auto known = [](std::uint32_t id) { return scenario().findAgent(id) != nullptr; };
  if (decode(data, size, m)) (void)agent::checkPriority(m, known, out);
#elif SKYSWARM_FUZZ_TOPIC == 6
  Trajectory t;
  planning::SharedTrajectory out;
  if (decode(data, size, t) && agent::checkTrajectory(t, out).empty()) use(out);
#elif SKYSWARM_FUZZ_TOPIC == 7
  ControlCommand c;
  if (decode(data, size, c) && sim::commandProblem(c, l.rotor_speed_max).empty()) {
    require(sim::finiteCommand(c));
  }
#else
#error "SKYSWARM_FUZZ_TOPIC: 0..7"
#endif
  return 0;
}
