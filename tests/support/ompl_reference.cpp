#include "tests/support/ompl_reference.hpp"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>

namespace swarm::test {

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

Eigen::Vector2d point(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return {v->values[0], v->values[1]};
}

class GridMotionValidator : public ob::MotionValidator {
 public:
  GridMotionValidator(const ob::SpaceInformationPtr& si, const mapping::Clearance& c)
      : ob::MotionValidator(si), c_(c) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    return c_.segmentFree2D(point(a), point(b));
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>&) const override {
    return checkMotion(a, b);
  }

 private:
  const mapping::Clearance& c_;
};

}  // namespace

OmplResult solveOmpl(const mapping::Clearance& map, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                     const Eigen::Vector2d& start, const Eigen::Vector2d& goal, OmplPlanner planner, double seconds,
                     unsigned seed) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(seed);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds b(2);
  for (int i = 0; i < 2; ++i) {
    b.setLow(static_cast<unsigned>(i), lo[i]);
    b.setHigh(static_cast<unsigned>(i), hi[i]);
  }
  space->setBounds(b);
  og::SimpleSetup ss(space);
  ss.setStateValidityChecker([&map](const ob::State* s) { return map.free2D(point(s)); });
  ss.getSpaceInformation()->setMotionValidator(std::make_shared<GridMotionValidator>(ss.getSpaceInformation(), map));
  ob::ScopedState<> from(space), to(space);
  from[0] = start.x();
  from[1] = start.y();
  to[0] = goal.x();
  to[1] = goal.y();
  ss.setStartAndGoalStates(from, to, 0.5);
  switch (planner) {
    case OmplPlanner::kRrt: {
      auto p = std::make_shared<og::RRT>(ss.getSpaceInformation());
      p->setRange(3.0);
      p->setGoalBias(0.15);
      ss.setPlanner(p);
      break;
    }
    case OmplPlanner::kRrtConnect: {
      auto p = std::make_shared<og::RRTConnect>(ss.getSpaceInformation());
      p->setRange(3.0);
      ss.setPlanner(p);
      break;
    }
    case OmplPlanner::kRrtStar: {
      auto p = std::make_shared<og::RRTstar>(ss.getSpaceInformation());
      p->setRange(3.0);
      p->setGoalBias(0.15);
      ss.setPlanner(p);
      break;
    }
  }
  ss.setup();
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus st = ss.solve(seconds);
  OmplResult r;
  r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.solved = st == ob::PlannerStatus::EXACT_SOLUTION;
  if (r.solved) {
    for (const ob::State* s : ss.getSolutionPath().getStates()) r.path.push_back(point(s));
  }
  return r;
}

}  // namespace swarm::test
