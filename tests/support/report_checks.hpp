#pragma once
// What every whole-mission test asks of the world's report: success, no collision of any kind, and every pair
// of vehicles at least d_uav apart at all times (a single vehicle has no separation).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/config/planner_params.hpp"

namespace swarm::test {

inline void expectSafeSuccess(const nlohmann::json& report) {
  ASSERT_TRUE(report.is_object()) << "no report";
  EXPECT_TRUE(report.value("success", false)) << report.dump(1);
  EXPECT_EQ(report["collisions"]["obstacle"], 0) << report.dump(1);
  EXPECT_EQ(report["collisions"]["inter_agent"], 0) << report.dump(1);
  if (report["agents"].size() < 2 && report["min_separation_m"].is_null()) return;
  ASSERT_TRUE(report["min_separation_m"].is_number()) << report.dump(1);
  EXPECT_GE(report["min_separation_m"].get<double>(), config::PlannerParams().d_uav) << report.dump(1);
}

}  // namespace swarm::test
