#include "twintex/stitch/icp.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace twintex {

double Rigid2::AngleDeg() const { return std::atan2(R(1, 0), R(0, 0)) * 180 / M_PI; }

std::string IcpOptions::Check() const {
  if (!(max_distance > 0) || !(merge_point_distance >= 0)) return "icp distances must be positive";
  if (!(trim > 0 && trim <= 1)) return "icp.trim must be in (0, 1]";
  if (max_iterations < 1 || min_pairs < 2) return "icp.max_iterations >= 1 and icp.min_pairs >= 2";
  return {};
}

std::vector<Eigen::Vector2d> MergeClosePoints(const std::vector<Eigen::Vector2d>& points,
                                              double distance) {
  std::vector<Eigen::Vector2d> sums;
  std::vector<int> counts;
  for (const Eigen::Vector2d& p : points) {
    bool joined = false;
    for (size_t k = 0; k < sums.size() && !joined; ++k)
      if ((sums[k] / counts[k] - p).norm() < distance) sums[k] += p, ++counts[k], joined = true;
    if (!joined) sums.push_back(p), counts.push_back(1);
  }
  for (size_t k = 0; k < sums.size(); ++k) sums[k] /= counts[k];
  return sums;
}

namespace {

// Least-squares rotation and translation taking a onto b (2D Kabsch).
Rigid2 Kabsch(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= a.size(), mb /= b.size();
  double sxx = 0, sxy = 0;  // sum of dot and cross products of centred pairs
  for (size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector2d p = a[i] - ma, q = b[i] - mb;
    sxx += p.dot(q);
    sxy += p.x() * q.y() - p.y() * q.x();
  }
  const double theta = std::atan2(sxy, sxx);
  Rigid2 r;
  r.R << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  r.t = mb - r.R * ma;
  return r;
}

}  // namespace

IcpResult AlignRigid(const std::vector<Eigen::Vector2d>& source,
                     const std::vector<Eigen::Vector2d>& target, const IcpOptions& o) {
  struct Pair {
    double d2;
    size_t s, t;
  };
  // Nearest-target pairs within max_distance, one source point per target point (the closest),
  // the best `trim` fraction kept.
  auto pairs_under = [&](const Rigid2& T) {
    std::vector<Pair> pairs;
    for (size_t i = 0; i < source.size(); ++i) {
      const Eigen::Vector2d p = T(source[i]);
      double best = std::numeric_limits<double>::infinity();
      size_t bt = 0;
      for (size_t j = 0; j < target.size(); ++j) {
        const double d2 = (target[j] - p).squaredNorm();
        if (d2 < best) best = d2, bt = j;
      }
      if (best <= o.max_distance * o.max_distance) pairs.push_back({best, i, bt});
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d2 < b.d2; });
    std::vector<bool> target_used(target.size(), false);
    std::vector<Pair> unique;
    for (const Pair& p : pairs)
      if (!target_used[p.t]) target_used[p.t] = true, unique.push_back(p);
    const size_t keep = std::max<size_t>(std::min<size_t>(unique.size(), o.min_pairs),
                                         static_cast<size_t>(std::ceil(o.trim * unique.size())));
    unique.resize(std::min(keep, unique.size()));
    return unique;
  };
  auto rms = [](const std::vector<Pair>& pairs) {
    double sum = 0;
    for (const Pair& p : pairs) sum += p.d2;
    return pairs.empty() ? 0.0 : std::sqrt(sum / pairs.size());
  };
  IcpResult result;
  if (source.empty() || target.empty()) return result;
  std::vector<Pair> pairs = pairs_under(Rigid2{});
  if (static_cast<int>(pairs.size()) < o.min_pairs) return result;
  result.rms_before = rms(pairs);
  Rigid2 T;
  double previous = result.rms_before;
  for (int it = 0; it < o.max_iterations; ++it) {
    std::vector<Eigen::Vector2d> a, b;
    for (const Pair& p : pairs) a.push_back(source[p.s]), b.push_back(target[p.t]);
    const Rigid2 next = Kabsch(a, b);  // from the original points: the total transform
    std::vector<Pair> next_pairs = pairs_under(next);
    result.iterations = it + 1;
    if (static_cast<int>(next_pairs.size()) < o.min_pairs) break;
    const double r = rms(next_pairs);
    T = next;
    pairs = std::move(next_pairs);
    if (previous - r < 1e-4) break;
    previous = r;
  }
  result.transform = T;
  result.pairs = pairs.size();
  result.rms_after = rms(pairs);
  result.converged = true;
  return result;
}

}  // namespace twintex
