// Rigid alignment (paper §5.2, "Rigid alignment"): ICP (Besl and McKay 1992) of LoL0 end points
// onto the end points of the proxy boundary B_i, trimmed, with a rejection distance.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace twintex {

// p -> R p + t in the plane.
struct Rigid2 {
  Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const { return R * p + t; }
  Rigid2 Inverse() const { return {R.transpose(), -(R.transpose() * t)}; }
  double AngleDeg() const;
};

struct IcpOptions {
  double max_distance = 30;          // icp.max_distance (px, scaled): pairs farther are rejected
  double merge_point_distance = 10;  // icp.merge_point_distance (px, scaled)
  double trim = 0.5;                 // the best fraction of the accepted pairs is used
  int max_iterations = 50;
  int min_pairs = 3;
  std::string Check() const;
};

struct IcpResult {
  Rigid2 transform;
  size_t pairs = 0;       // correspondences used in the last iteration
  double rms_before = 0;  // of the accepted pairs at the start, px
  double rms_after = 0;   // after alignment, px
  int iterations = 0;
  bool converged = false;  // false: too few pairs; the transform is the identity
};

// Points closer than `distance` replaced by their mean (greedy clustering).
std::vector<Eigen::Vector2d> MergeClosePoints(const std::vector<Eigen::Vector2d>& points,
                                              double distance);

// Aligns `source` onto `target` (each source point to its nearest target point).
IcpResult AlignRigid(const std::vector<Eigen::Vector2d>& source,
                     const std::vector<Eigen::Vector2d>& target, const IcpOptions& options);

}  // namespace twintex
