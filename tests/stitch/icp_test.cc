#include "twintex/stitch/icp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace twintex {
namespace {

TEST(IcpTest, RecoversAKnownRigidMotionDespiteOutliers) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 400);
  std::vector<Eigen::Vector2d> target;
  for (int i = 0; i < 60; ++i) target.emplace_back(u(rng), u(rng));
  Rigid2 truth;
  const double a = 1.5 * M_PI / 180;
  truth.R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  truth.t = {4, -3};
  // Source = truth^-1(target), plus points far from any target (rejected by max_distance).
  const Rigid2 inv = truth.Inverse();
  std::vector<Eigen::Vector2d> source;
  for (const auto& p : target) source.push_back(inv(p));
  for (int i = 0; i < 10; ++i) source.emplace_back(1000 + 50 * i, -500);
  IcpOptions o;
  o.trim = 1.0;
  const IcpResult r = AlignRigid(source, target, o);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.transform.AngleDeg(), 1.5, 1e-6);
  EXPECT_NEAR((r.transform.t - truth.t).norm(), 0, 1e-6);
  EXPECT_LT(r.rms_after, 1e-6);
  EXPECT_GT(r.rms_before, 1);
  EXPECT_EQ(r.pairs, 60u);
}

TEST(IcpTest, TooFewPairsGiveTheIdentity) {
  const IcpResult r = AlignRigid({{0, 0}, {500, 500}}, {{1, 1}, {900, 0}}, IcpOptions{});
  EXPECT_FALSE(r.converged);
  EXPECT_TRUE(r.transform.R.isIdentity());
  EXPECT_TRUE(r.transform.t.isZero());
}

TEST(IcpTest, MergesClosePoints) {
  const auto merged = MergeClosePoints({{0, 0}, {2, 0}, {100, 0}, {101, 1}}, 10);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_NEAR(merged[0].x(), 1, 1e-12);
  EXPECT_NEAR(merged[1].x(), 100.5, 1e-12);
}

}  // namespace
}  // namespace twintex
