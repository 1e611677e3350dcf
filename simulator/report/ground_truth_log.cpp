#include "simulator/report/ground_truth_log.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "simulator/report/mission_recorder.hpp"

namespace swarm::sim {
namespace {

constexpr const char* kHeader = "t,id,x,y,z,vx,vy,vz,qw,qx,qy,qz,mode";

bool modeFromName(const std::string& name, VehicleMode& out) {
  for (VehicleMode m : {VehicleMode::kLanded, VehicleMode::kFlying, VehicleMode::kFailsafe, VehicleMode::kCrashed,
                        VehicleMode::kLost}) {
    if (name == vehicleModeName(m)) {
      out = m;
      return true;
    }
  }
  return false;
}

}  // namespace

void writeGroundTruthHeader(std::FILE* out) { std::fprintf(out, "%s\n", kHeader); }

void writeGroundTruthRow(std::FILE* out, double t, const VehicleState& s) {
  std::fprintf(out, "%.17g,%u,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%s\n", t, s.id,
               s.position.x(), s.position.y(), s.position.z(), s.velocity.x(), s.velocity.y(), s.velocity.z(),
               s.orientation.w(), s.orientation.x(), s.orientation.y(), s.orientation.z(), vehicleModeName(s.mode));
}

GroundTruthLog readGroundTruthLog(const std::string& path, const Scenario& sc) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument(path + ": cannot read it");
  const double dt = 1.0 / sc.world.control_rate_hz;
  const std::size_t n = sc.agents.size();
  GroundTruthLog log;
  LoggedTick current;
  std::uint64_t offset = 0;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const bool complete_line = !in.eof();  // a last line without its newline was cut off
    offset += line.size() + (complete_line ? 1 : 0);
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (number == 1) {
      if (line != kHeader) throw std::invalid_argument(where + "not a ground-truth log (header '" + line + "')");
      log.complete_bytes = offset;
      continue;
    }
    if (!complete_line) break;
    std::istringstream row(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(row, cell, ',')) cells.push_back(cell);
    if (cells.size() != 13) throw std::invalid_argument(where + "expected 13 columns, found " + std::to_string(cells.size()));
    double v[12];
    try {
      for (int k = 0; k < 12; ++k) {
        std::size_t used = 0;
        v[k] = std::stod(cells[static_cast<std::size_t>(k)], &used);
        if (used != cells[static_cast<std::size_t>(k)].size() || !std::isfinite(v[k])) throw std::invalid_argument("");
      }
    } catch (const std::exception&) {
      throw std::invalid_argument(where + "a column is not a finite number");
    }
    VehicleState s;
    s.id = static_cast<std::uint32_t>(v[1]);
    s.position = {v[2], v[3], v[4]};
    s.velocity = {v[5], v[6], v[7]};
    s.orientation = Eigen::Quaterniond(v[8], v[9], v[10], v[11]);
    if (!modeFromName(cells[12], s.mode)) throw std::invalid_argument(where + "unknown mode '" + cells[12] + "'");
    const double ticks = v[0] / dt;
    if (v[0] < 0 || std::abs(ticks - std::round(ticks)) > 1e-6) {
      throw std::invalid_argument(where + "t = " + cells[0] + " is not a tick of the scenario's control period");
    }
    const auto tick = static_cast<std::uint64_t>(std::llround(ticks));
    if (current.states.empty()) {
      if (!log.ticks.empty() && tick <= log.ticks.back().tick) throw std::invalid_argument(where + "tick out of order");
      current.tick = tick;
      current.t = v[0];
    } else if (tick != current.tick) {
      throw std::invalid_argument(where + "tick " + std::to_string(current.tick) + " has only " +
                                  std::to_string(current.states.size()) + " of " + std::to_string(n) + " vehicles");
    }
    const std::size_t index = current.states.size();
    if (s.id != sc.agents[index].id || v[1] != static_cast<double>(s.id)) {
      throw std::invalid_argument(where + "expected vehicle " + std::to_string(sc.agents[index].id) + ", found " +
                                  cells[1]);
    }
    current.states.push_back(s);
    if (current.states.size() == n) {
      log.ticks.push_back(std::move(current));
      current = LoggedTick();
      log.complete_bytes = offset;
    }
  }
  return log;
}

}  // namespace swarm::sim
