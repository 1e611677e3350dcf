#pragma once
// What every whole-mission test asks of the world's report: success, no collision of any kind, nothing dropped
// by a full reader queue or a refused write, and every pair of vehicles at least d_uav apart at all times (a
// single vehicle has no separation); and what a mission with a fault in it must still give.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <vector>

#include "common/config/planner_params.hpp"

namespace swarm::test {

inline void expectSafeSuccess(const nlohmann::json& report) {
  ASSERT_TRUE(report.is_object()) << "no report";
  EXPECT_TRUE(report.value("success", false)) << report.dump(1);
  EXPECT_EQ(report["collisions"]["obstacle"], 0) << report.dump(1);
  EXPECT_EQ(report["collisions"]["inter_agent"], 0) << report.dump(1);
  // Nothing lost on the way: no reader queue overflowed, no write was refused (the world's and each agent's).
  EXPECT_EQ(report["world_drops"]["overflowed_samples"], 0) << report.dump(1);
  EXPECT_EQ(report["world_drops"]["refused_writes"], 0) << report.dump(1);
  for (const auto& a : report["agents"]) {
    EXPECT_EQ(a.value("agent_overflowed_samples", 0), 0) << a.dump(1);
    EXPECT_EQ(a.value("agent_refused_writes", 0), 0) << a.dump(1);
  }
  if (report["agents"].size() < 2 && report["min_separation_m"].is_null()) return;
  ASSERT_TRUE(report["min_separation_m"].is_number()) << report.dump(1);
  EXPECT_GE(report["min_separation_m"].get<double>(), config::PlannerParams().d_uav) << report.dump(1);
}

// A realtime mission that flew in real time: the world let at most `fraction` of the run's sim time slip (it
// falls behind on a loaded host and then lets sim time slip rather than race), so the delays and timeouts the
// vehicles saw in sim time are the ones the test set on the wall clock.
inline void expectRealtimeHeld(const nlohmann::json& report, double fraction = 0.02) {
  ASSERT_TRUE(report.is_object()) << "no report";
  ASSERT_EQ(report["clock"], "realtime") << report.dump(1);
  ASSERT_TRUE(report["sim_time_slipped_s"].is_number()) << report.dump(1);
  const double slipped = report["sim_time_slipped_s"], sim = report["sim_time_s"];
  EXPECT_LE(slipped, fraction * sim) << "the world slipped " << slipped << " s of " << sim
                                     << " s of sim time (realtime factor " << report["realtime_factor"]
                                     << ", latest tick " << report["max_tick_lateness_ms"] << " ms late)";
}

// A mission with a fault in it: no collision of any kind, every pair of vehicles (the faulty ones too) at least
// d_uav apart, and every vehicle but the faulty ones at its goal.
inline void expectSafeDespite(const nlohmann::json& report, const std::vector<unsigned>& faulty) {
  ASSERT_TRUE(report.is_object()) << "no report";
  EXPECT_EQ(report["collisions"]["obstacle"], 0) << report.dump(1);
  EXPECT_EQ(report["collisions"]["inter_agent"], 0) << report.dump(1);
  ASSERT_TRUE(report["min_separation_m"].is_number()) << report.dump(1);
  EXPECT_GE(report["min_separation_m"].get<double>(), config::PlannerParams().d_uav) << report.dump(1);
  for (const auto& a : report["agents"]) {
    const unsigned id = a["id"];
    if (std::find(faulty.begin(), faulty.end(), id) != faulty.end()) continue;
    EXPECT_TRUE(a.value("reached_goal", false)) << "agent " << id << "\n" << report.dump(1);
  }
}

}  // namespace swarm::test
