#include "twintex/lines/levels_of_lines.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

namespace twintex {

std::string LineOptions::Check() const {
  if (const std::string p = elsed.Check(); !p.empty()) return p;
  if (!(reference_size >= 64)) return "lines.reference_size must be >= 64";
  if (!(merge_cos > 0 && merge_cos <= 1)) return "lines.merge_cos must be in (0, 1]";
  for (double v : {merge_distance, merge_gap, min_length, match_distance, match_nonoverlap,
                   cluster_min_length})
    if (!(v >= 0)) return "lines: pixel thresholds must be >= 0";
  if (!(match_angle_deg > 0 && match_angle_deg < 90))
    return "lines.match_angle_deg must be in (0, 90)";
  if (!(max_center_distance > 0) || !(max_radius > 0)) return "cluster distances must be positive";
  return {};
}

double LineOptions::Scale(const cv::Size& size) const {
  return std::min(1.0, std::max(size.width, size.height) / reference_size);
}

namespace {

// Total-least-squares line through end points weighted by segment length, spanning the
// projections of all end points.
LineSegment FitSpan(const std::vector<const LineSegment*>& parts) {
  double w = 0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const LineSegment* s : parts) {
    const double l = std::max(s->Length(), 1e-6);
    mean += l * (s->a + s->b);
    w += 2 * l;
  }
  mean /= w;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const LineSegment* s : parts) {
    const double l = std::max(s->Length(), 1e-6);
    for (const Eigen::Vector2d& p : {s->a, s->b}) cov += l * (p - mean) * (p - mean).transpose();
  }
  // Direction: the longest part's when the fit is degenerate.
  Eigen::Vector2d d = parts.front()->Direction();
  if (cov.trace() > 1e-12) {
    const double theta = 0.5 * std::atan2(2 * cov(0, 1), cov(0, 0) - cov(1, 1));
    const Eigen::Vector2d e(std::cos(theta), std::sin(theta));
    d = e.dot(d) < 0 ? Eigen::Vector2d(-e) : e;
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const LineSegment* s : parts)
    for (const Eigen::Vector2d& p : {s->a, s->b})
      lo = std::min(lo, (p - mean).dot(d)), hi = std::max(hi, (p - mean).dot(d));
  return {mean + lo * d, mean + hi * d};
}

bool Mergeable(const LineSegment& g, const LineSegment& s, double merge_cos, double distance,
               double gap) {
  if (std::abs(g.Direction().dot(s.Direction())) < merge_cos) return false;
  if (EndPointDistance(s, g) > distance) return false;
  // Gap along the line between the two spans (negative when they overlap).
  const Eigen::Vector2d d = g.Direction();
  double s0 = (s.a - g.a).dot(d), s1 = (s.b - g.a).dot(d);
  if (s0 > s1) std::swap(s0, s1);
  const double between = std::max(s0 - g.Length(), -s1);
  return between <= gap;
}

}  // namespace

LineSet MergeLines(const LineSet& segments, double merge_cos, double distance, double gap,
                   double min_length) {
  std::vector<size_t> order(segments.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return segments[a].Length() > segments[b].Length(); });
  // Greedy from the longest; repeated until nothing merges (a merged line can reach others).
  std::vector<LineSegment> lines;
  for (size_t i : order) lines.push_back(segments[i]);
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<LineSegment> next;
    std::vector<bool> taken(lines.size(), false);
    for (size_t i = 0; i < lines.size(); ++i) {
      if (taken[i]) continue;
      std::vector<const LineSegment*> parts = {&lines[i]};
      LineSegment g = lines[i];
      for (size_t j = i + 1; j < lines.size(); ++j) {
        if (taken[j] || !Mergeable(g, lines[j], merge_cos, distance, gap)) continue;
        parts.push_back(&lines[j]);
        taken[j] = true;
        g = FitSpan(parts);
        changed = true;
      }
      next.push_back(g);
    }
    lines = std::move(next);
  }
  LineSet out;
  for (const LineSegment& l : lines)
    if (l.Length() >= min_length) out.push_back(l);
  return out;
}

std::vector<BoundaryEdge> BoundaryEdges(const std::vector<std::vector<Eigen::Vector2d>>& loops) {
  std::vector<BoundaryEdge> edges;
  for (const auto& loop : loops) {
    const int n = static_cast<int>(loop.size()), base = static_cast<int>(edges.size());
    if (n < 2) continue;
    for (int i = 0; i < n; ++i) {
      BoundaryEdge e;
      e.segment = {loop[i], loop[(i + 1) % n]};
      e.prev = base + (i + n - 1) % n;
      e.next = base + (i + 1) % n;
      edges.push_back(e);
    }
  }
  return edges;
}

LoL1 MatchBoundary(const LineSet& lines, const std::vector<BoundaryEdge>& boundary,
                   double angle_deg, double distance, double nonoverlap) {
  LoL1 out;
  auto matches = [&](const LineSegment& l, const LineSegment& b) {
    return AngleDeg(l, b) <= angle_deg && EndPointDistance(l, b) <= distance &&
           NonOverlap(l, b) <= nonoverlap;
  };
  // Each line matches the edge it is closest to among those passing θ, D_l and N.
  std::vector<std::vector<const LineSegment*>> per_edge(boundary.size());
  std::vector<bool> used(lines.size(), false);
  for (size_t i = 0; i < lines.size(); ++i) {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t m = 0; m < boundary.size(); ++m)
      if (matches(lines[i], boundary[m].segment)) {
        const double d = EndPointDistance(lines[i], boundary[m].segment);
        if (d < best_d) best_d = d, best = static_cast<int>(m);
      }
    if (best < 0) continue;
    ++out.matched_before_refinement;
    // i) tiny matches are noise: shorter than a tenth of the edge and than 4 D_l.
    if (lines[i].Length() < std::min(0.1 * boundary[best].segment.Length(), 4 * distance)) {
      ++out.dropped_tiny;
      used[i] = true;
      continue;
    }
    per_edge[best].push_back(&lines[i]);
    used[i] = true;
  }
  // ii) one line per edge, oriented like the edge.
  std::vector<std::optional<LineSegment>> hat(boundary.size());
  for (size_t m = 0; m < boundary.size(); ++m) {
    if (per_edge[m].empty()) continue;
    out.merged += per_edge[m].size() - 1;
    LineSegment l = per_edge[m].size() == 1 ? *per_edge[m][0] : FitSpan(per_edge[m]);
    if (l.Direction().dot(boundary[m].segment.Direction()) < 0) std::swap(l.a, l.b);
    hat[m] = l;
  }
  // iv) connect across an unmatched edge b_o whose neighbours both matched, when the inserted
  // line matches b_o.
  for (size_t o = 0; o < boundary.size(); ++o) {
    if (hat[o]) continue;
    const int p = boundary[o].prev, q = boundary[o].next;
    if (p < 0 || q < 0 || !hat[p] || !hat[q] || p == q) continue;
    const LineSegment inserted{hat[p]->b, hat[q]->a};
    if (inserted.Length() > 1e-6 && matches(inserted, boundary[o].segment)) {
      hat[o] = inserted;
      ++out.connected;
    }
  }
  // iii) neighbours meet at a common end point (their lines' intersection), when it lies near
  // the shared boundary vertex.
  for (size_t m = 0; m < boundary.size(); ++m) {
    const int q = boundary[m].next;
    if (q < 0 || !hat[m] || !hat[q]) continue;
    Eigen::Vector2d x;
    if (AngleDeg(*hat[m], *hat[q]) < 10 || !Intersect(*hat[m], *hat[q], &x)) continue;
    if ((x - boundary[m].segment.b).norm() > 3 * distance + nonoverlap) continue;
    hat[m]->b = x;
    hat[q]->a = x;
    ++out.extended;
  }
  for (size_t m = 0; m < boundary.size(); ++m)
    if (hat[m] && hat[m]->Length() > 1)
      out.lines.push_back(*hat[m]), out.edge.push_back(static_cast<int>(m));
  for (size_t i = 0; i < lines.size(); ++i)
    if (!used[i]) out.lines.push_back(lines[i]), out.edge.push_back(-1);
  return out;
}

std::vector<LineCluster> ClusterLines(const LineSet& lines, const cv::Size& size, double min_length,
                                      double max_center_distance, double max_radius) {
  // Features: direction angle / π in [0, 1) (circular) and signed centre distance / diagonal.
  const Eigen::Vector2d centre(size.width / 2.0, size.height / 2.0);
  const double diag = std::hypot(size.width, size.height);
  struct Item {
    int line;
    double a, d;
  };
  std::vector<Item> items;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].Length() < min_length) continue;
    Eigen::Vector2d dir = lines[i].Direction();
    double ang = std::atan2(dir.y(), dir.x());
    if (ang < 0) ang += M_PI;
    if (ang >= M_PI) ang -= M_PI;
    LineSegment l = lines[i];
    if ((l.b - l.a).dot(Eigen::Vector2d(std::cos(ang), std::sin(ang))) < 0) std::swap(l.a, l.b);
    items.push_back({static_cast<int>(i), ang / M_PI, l.SignedDistance(centre) / diag});
  }
  auto dist = [](double a1, double d1, double a2, double d2) {
    double da = std::abs(a1 - a2);
    da = std::min(da, 1 - da);
    return std::hypot(da, d1 - d2);
  };
  struct Centre {
    double a, d;
  };
  // Circular mean of the angles and mean distance of the items with label k.
  auto centre_of = [&](const std::vector<int>& label, int k, Centre* c) {
    double sx = 0, sy = 0, sd = 0;
    int n = 0;
    for (size_t i = 0; i < items.size(); ++i)
      if (label[i] == k)
        sx += std::cos(2 * M_PI * items[i].a), sy += std::sin(2 * M_PI * items[i].a),
            sd += items[i].d, ++n;
    if (!n) return false;
    double a = std::atan2(sy, sx) / (2 * M_PI);
    *c = {a < 0 ? a + 1 : a, sd / n};
    return true;
  };
  auto assign = [&](const std::vector<Centre>& centres, std::vector<int>* label) {
    for (size_t i = 0; i < items.size(); ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (size_t k = 0; k < centres.size(); ++k) {
        const double dd = dist(items[i].a, items[i].d, centres[k].a, centres[k].d);
        if (dd < best) best = dd, (*label)[i] = static_cast<int>(k);
      }
    }
  };
  std::vector<Centre> centres;
  if (!items.empty()) centres.push_back({items[0].a, items[0].d});
  std::vector<int> label(items.size(), 0);
  // Dynamic K-means: assign and update; split a cluster wider than max_radius (its farthest
  // member becomes a centre); merge two clusters whose centres are closer than
  // max_center_distance when their union stays within max_radius; until nothing changes.
  for (int iter = 0; iter < 200 && !items.empty(); ++iter) {
    assign(centres, &label);
    std::vector<Centre> next;
    std::vector<int> remap(centres.size(), -1);
    for (size_t k = 0; k < centres.size(); ++k) {
      Centre c;
      if (centre_of(label, static_cast<int>(k), &c))
        remap[k] = static_cast<int>(next.size()), next.push_back(c);
    }
    for (int& l : label) l = remap[l];
    bool changed = false;
    // Split.
    const size_t n = next.size();
    std::vector<double> radius(n, 0);
    std::vector<int> farthest(n, -1);
    for (size_t i = 0; i < items.size(); ++i) {
      const double dd = dist(items[i].a, items[i].d, next[label[i]].a, next[label[i]].d);
      if (dd > radius[label[i]]) radius[label[i]] = dd, farthest[label[i]] = static_cast<int>(i);
    }
    for (size_t k = 0; k < n; ++k)
      if (radius[k] > max_radius)
        next.push_back({items[farthest[k]].a, items[farthest[k]].d}), changed = true;
    // Merge (only clusters that were not split).
    for (size_t i = 0; i < n && !changed; ++i)
      for (size_t j = i + 1; j < n && !changed; ++j) {
        if (dist(next[i].a, next[i].d, next[j].a, next[j].d) >= max_center_distance) continue;
        std::vector<int> joined = label;
        for (int& l : joined) l = l == static_cast<int>(j) ? static_cast<int>(i) : l;
        Centre c;
        centre_of(joined, static_cast<int>(i), &c);
        double r = 0;
        for (size_t t = 0; t < items.size(); ++t)
          if (joined[t] == static_cast<int>(i))
            r = std::max(r, dist(items[t].a, items[t].d, c.a, c.d));
        if (r <= max_radius) {
          next[i] = c;
          next.erase(next.begin() + j);
          changed = true;
        }
      }
    const bool stable = !changed && next.size() == centres.size();
    centres = std::move(next);
    if (stable) break;
  }
  assign(centres, &label);
  std::vector<LineCluster> clusters(centres.size());
  for (size_t k = 0; k < centres.size(); ++k)
    clusters[k].angle = centres[k].a * M_PI, clusters[k].distance = centres[k].d;
  for (size_t i = 0; i < items.size(); ++i) clusters[label[i]].members.push_back(items[i].line);
  std::vector<LineCluster> out;
  for (LineCluster& c : clusters) {
    if (c.members.empty()) continue;
    int longest = c.members[0];
    for (int m : c.members)
      if (lines[m].Length() > lines[longest].Length()) longest = m;
    c.representative = lines[longest];
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace twintex
