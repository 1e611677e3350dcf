// The uniform B-spline: the basis matrix is the known quintic one and a partition of unity; the spline is
// continuous at every knot up to derivative k-2; derivatives match finite differences; a spline of
// collinear equally spaced points moves at constant speed.
#include <gtest/gtest.h>

#include "common/core/random.hpp"
#include "common/math/bspline.hpp"

namespace swarm {
namespace {

TEST(BSpline, QuinticBasisMatrixIsTheKnownOne) {
  Eigen::MatrixXd expected(6, 6);
  expected << 1, 26, 66, 26, 1, 0,
              -5, -50, 0, 50, 5, 0,
              10, 20, -60, 20, 10, 0,
              -10, 20, 0, -20, 10, 0,
              5, -20, 30, -20, 5, 0,
              -1, 5, -10, 10, -5, 1;
  expected /= 120.0;
  EXPECT_LT((bsplineBasisMatrix(6) - expected).cwiseAbs().maxCoeff(), 1e-12);
  // Cubic, for a second known case.
  Eigen::MatrixXd cubic(4, 4);
  cubic << 1, 4, 1, 0, -3, 0, 3, 0, 3, -6, 3, 0, -1, 3, -3, 1;
  cubic /= 6.0;
  EXPECT_LT((bsplineBasisMatrix(4) - cubic).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(BSpline, BasisIsAPartitionOfUnity) {
  for (int k = 2; k <= 8; ++k) {
    const Eigen::MatrixXd m = bsplineBasisMatrix(k);
    for (double u : {0.0, 0.3, 0.77, 1.0}) {
      Eigen::RowVectorXd powers(k);
      for (int p = 0; p < k; ++p) powers[p] = std::pow(u, p);
      EXPECT_NEAR((powers * m).sum(), 1.0, 1e-12) << "k=" << k << " u=" << u;
    }
  }
}

UniformBSpline randomSpline(int order, int points, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector3d> cps;
  for (int i = 0; i < points; ++i) cps.emplace_back(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 3));
  return UniformBSpline(cps, order, 2.0, 0.4);
}

TEST(BSpline, ContinuousAtEveryKnotUpToDerivativeKMinus2) {
  for (int order : {4, 6}) {
    const UniformBSpline s = randomSpline(order, 15, 7);
    for (int knot = 1; knot < s.segments(); ++knot) {
      const double t = s.startTime() + knot * s.knotInterval();
      for (int d = 0; d <= order - 2; ++d) {
        const Eigen::Vector3d left = s.evaluate(t - 1e-9, d), right = s.evaluate(t + 1e-9, d);
        const double scale = 1.0 + left.norm();
        EXPECT_LT((left - right).norm() / scale, 1e-5) << "order " << order << " knot " << knot << " d " << d;
      }
    }
  }
}

TEST(BSpline, DerivativesMatchFiniteDifferences) {
  const UniformBSpline s = randomSpline(6, 12, 3);
  const double h = 1e-5;
  for (double t = s.startTime() + 0.05; t < s.endTime() - 0.05; t += 0.137) {
    for (int d = 0; d < 4; ++d) {
      const Eigen::Vector3d fd = (s.evaluate(t + h, d) - s.evaluate(t - h, d)) / (2 * h);
      const Eigen::Vector3d an = s.evaluate(t, d + 1);
      EXPECT_LT((fd - an).norm(), 1e-4 * (1.0 + an.norm())) << "t=" << t << " d=" << d;
    }
  }
}

TEST(BSpline, EquallySpacedCollinearPointsGiveConstantVelocity) {
  std::vector<Eigen::Vector3d> cps;
  for (int i = 0; i < 10; ++i) cps.emplace_back(0.5 * i, 0, 1);
  const UniformBSpline s(cps, 6, 0.0, 0.25);
  for (double t = 0; t <= s.endTime(); t += 0.1) {
    EXPECT_NEAR(s.evaluate(t, 1).x(), 2.0, 1e-9);
    EXPECT_NEAR(s.evaluate(t, 2).norm(), 0.0, 1e-8);
  }
  // Outside the interval it rests at the boundary.
  EXPECT_EQ(s.evaluate(-5.0), s.evaluate(0.0));
  EXPECT_EQ(s.evaluate(1e6), s.evaluate(s.endTime()));
  EXPECT_EQ(s.evaluate(1e6, 1), Eigen::Vector3d::Zero());
  EXPECT_EQ(s.evaluate(-1.0, 2), Eigen::Vector3d::Zero());
}

TEST(BSpline, RefusesImpossibleDefinitions) {
  EXPECT_THROW(UniformBSpline({Eigen::Vector3d::Zero()}, 6, 0, 0.5), std::invalid_argument);
  EXPECT_THROW(UniformBSpline(std::vector<Eigen::Vector3d>(6, Eigen::Vector3d::Zero()), 6, 0, 0.0),
               std::invalid_argument);
  EXPECT_THROW(UniformBSpline(std::vector<Eigen::Vector3d>(6, Eigen::Vector3d::Zero()), 6, std::nan(""), 0.5),
               std::invalid_argument);
}

}  // namespace
}  // namespace swarm
