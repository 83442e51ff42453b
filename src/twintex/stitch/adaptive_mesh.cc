#include "twintex/stitch/adaptive_mesh.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Constrained_triangulation_plus_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace twintex {

std::string WarpOptions::Check() const {
  for (double l : {lambda_align, lambda_preserve, lambda_regular, lambda_smooth})
    if (!(l >= 0) || !std::isfinite(l)) return "warp lambdas must be finite and >= 0";
  if (!(lambda_regular > 0 || lambda_smooth > 0))
    return "warp.lambda_regular or warp.lambda_smooth must be > 0";
  if (max_cg_iterations < 1 || !(cg_tolerance > 0) || repair_rounds < 0)
    return "warp solver settings must be positive";
  return {};
}

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using CDTP = CGAL::Constrained_triangulation_plus_2<CDT>;

// Liang-Barsky clipping of a segment to [0,w] x [0,h].
bool Clip(LineSegment* s, double w, double h) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector2d d = s->b - s->a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {s->a.x(), w - s->a.x(), s->a.y(), h - s->a.y()};
  for (int i = 0; i < 4; ++i) {
    if (std::abs(p[i]) < 1e-12) {
      if (q[i] < 0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0)
      t0 = std::max(t0, r);
    else
      t1 = std::min(t1, r);
  }
  if (t0 >= t1) return false;
  const Eigen::Vector2d a = s->a + t0 * d, b = s->a + t1 * d;
  s->a = a, s->b = b;
  return true;
}

double SignedArea(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return 0.5 * ((b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()));
}

}  // namespace

AdaptiveMesh BuildAdaptiveMesh(const LineSet& lines, const cv::Size& size) {
  CDTP cdt;
  const double w = size.width, h = size.height;
  for (const auto& [x, y] : {std::pair{0.0, 0.0}, {w, 0.0}, {w, h}, {0.0, h}})
    cdt.insert(K::Point_2(x, y));
  std::vector<std::optional<CDTP::Constraint_id>> ids(lines.size());
  for (size_t i = 0; i < lines.size(); ++i) {
    LineSegment s = lines[i];
    if (!Clip(&s, w, h) || s.Length() < 1) continue;
    ids[i] = cdt.insert_constraint(K::Point_2(s.a.x(), s.a.y()), K::Point_2(s.b.x(), s.b.y()));
  }
  AdaptiveMesh mesh;
  int next = 0;
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
    v->info() = next++;
    mesh.vertices.emplace_back(v->point().x(), v->point().y());
  }
  mesh.offsets.assign(mesh.vertices.size(), Eigen::Vector2d::Zero());
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    std::array<int, 3> t = {f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
    if (SignedArea(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]) < 0)
      std::swap(t[1], t[2]);
    mesh.triangles.push_back(t);
  }
  mesh.line_vertices.resize(lines.size());
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!ids[i]) continue;
    for (auto v = cdt.vertices_in_constraint_begin(*ids[i]);
         v != cdt.vertices_in_constraint_end(*ids[i]); ++v)
      mesh.line_vertices[i].push_back((*v)->info());
  }
  return mesh;
}

WarpReport SolveWarp(const std::vector<LineMatch>& matches, const WarpOptions& o,
                     AdaptiveMesh* mesh) {
  WarpReport report;
  const int n = static_cast<int>(mesh->vertices.size());
  std::vector<Eigen::Triplet<double>> triplets;
  std::vector<double> rhs;
  auto row = [&](std::initializer_list<std::pair<int, double>> coefficients, double b) {
    const int r = static_cast<int>(rhs.size());
    for (const auto& [col, value] : coefficients) triplets.emplace_back(r, col, value);
    rhs.push_back(b);
  };
  const auto& V = mesh->vertices;
  std::vector<const LineSegment*> reference_of(mesh->line_vertices.size(), nullptr);
  for (const LineMatch& m : matches)
    if (m.line >= 0 && m.line < static_cast<int>(reference_of.size()))
      reference_of[m.line] = &m.reference;
  // RMS distance of the matched lines' end points (rest or deformed) to their reference lines.
  auto alignment_rms = [&](bool deformed) {
    double sum = 0;
    size_t count = 0;
    for (size_t j = 0; j < mesh->line_vertices.size(); ++j) {
      const auto& chain = mesh->line_vertices[j];
      if (chain.size() < 2 || !reference_of[j]) continue;
      for (int v : {chain.front(), chain.back()})
        sum += std::pow(reference_of[j]->SignedDistance(deformed ? mesh->Deformed(v) : V[v]), 2),
            ++count;
    }
    return count ? std::sqrt(sum / count) : 0.0;
  };
  // Ea: matched end points onto their reference lines.
  const double wa = std::sqrt(o.lambda_align), wl = std::sqrt(o.lambda_preserve);
  for (size_t j = 0; j < mesh->line_vertices.size(); ++j) {
    const auto& chain = mesh->line_vertices[j];
    if (chain.size() < 2 || !reference_of[j]) continue;
    const LineSegment& ref = *reference_of[j];
    const Eigen::Vector2d nr = ref.Normal();
    const double c = nr.dot(ref.a);
    for (int v : {chain.front(), chain.back()})
      row({{2 * v, wa * nr.x()}, {2 * v + 1, wa * nr.y()}}, wa * (c - nr.dot(V[v])));
  }
  report.alignment_rms_before = alignment_rms(false);
  // El: consecutive vertices of each line keep their difference along the line (straightness);
  // a matched line takes its reference's normal.
  for (size_t j = 0; j < mesh->line_vertices.size(); ++j) {
    const auto& chain = mesh->line_vertices[j];
    if (chain.size() < 2) continue;
    Eigen::Vector2d nj = (V[chain.back()] - V[chain.front()]).normalized();
    nj = Eigen::Vector2d(-nj.y(), nj.x());
    if (reference_of[j]) nj = reference_of[j]->Normal();
    for (size_t k = 0; k + 1 < chain.size(); ++k) {
      const int a = chain[k], b = chain[k + 1];
      row({{2 * a, wl * nj.x()},
           {2 * a + 1, wl * nj.y()},
           {2 * b, -wl * nj.x()},
           {2 * b + 1, -wl * nj.y()}},
          -wl * nj.dot(V[a] - V[b]));
    }
  }
  // Er and the smoothness term.
  const double wr = std::sqrt(o.lambda_regular), ws = std::sqrt(o.lambda_smooth);
  if (wr > 0)
    for (int v = 0; v < n; ++v) row({{2 * v, wr}}, 0), row({{2 * v + 1, wr}}, 0);
  if (ws > 0) {
    std::vector<std::pair<int, int>> edges;
    for (const auto& t : mesh->triangles)
      for (int e = 0; e < 3; ++e)
        edges.emplace_back(std::min(t[e], t[(e + 1) % 3]), std::max(t[e], t[(e + 1) % 3]));
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (const auto& [a, b] : edges)
      for (int d = 0; d < 2; ++d) row({{2 * a + d, ws}, {2 * b + d, -ws}}, 0);
  }
  Eigen::SparseMatrix<double> A(static_cast<int>(rhs.size()), 2 * n);
  A.setFromTriplets(triplets.begin(), triplets.end());
  const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(rhs.data(), rhs.size());
  // Normal equations A^T A x = A^T b by conjugate gradient (symmetric positive definite: Er > 0
  // or the smoothness term with the alignment rows pins the solution).
  const Eigen::SparseMatrix<double> AtA = (A.transpose() * A).pruned();
  const Eigen::VectorXd Atb = A.transpose() * b;
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
  cg.setMaxIterations(o.max_cg_iterations);
  cg.setTolerance(o.cg_tolerance);
  cg.compute(AtA);
  Eigen::VectorXd x = cg.solve(Atb);
  if (!x.allFinite()) x.setZero();
  report.cg_iterations = static_cast<int>(cg.iterations());
  report.energy_before = b.squaredNorm();
  for (int v = 0; v < n; ++v) mesh->offsets[v] = {x[2 * v], x[2 * v + 1]};
  // Repair: flipped or collapsed triangles (a flip is also how lines would cross).
  auto bad_triangles = [&] {
    std::vector<int> bad;
    for (size_t t = 0; t < mesh->triangles.size(); ++t) {
      const auto& f = mesh->triangles[t];
      const double a0 = SignedArea(V[f[0]], V[f[1]], V[f[2]]);
      if (a0 < 1e-6) continue;
      const double a1 =
          SignedArea(mesh->Deformed(f[0]), mesh->Deformed(f[1]), mesh->Deformed(f[2]));
      if (a1 < 0.05 * a0) bad.push_back(static_cast<int>(t));
    }
    return bad;
  };
  std::vector<int> bad = bad_triangles();
  report.foldovers_found = bad.size();
  for (int round = 0; round < o.repair_rounds && !bad.empty(); ++round) {
    for (int t : bad)
      for (int v : mesh->triangles[t]) mesh->offsets[v] *= 0.5;
    bad = bad_triangles();
  }
  report.foldovers_left = bad.size();
  for (int v = 0; v < n; ++v) x[2 * v] = mesh->offsets[v].x(), x[2 * v + 1] = mesh->offsets[v].y();
  report.energy_after = (A * x - b).squaredNorm();
  report.alignment_rms_after = alignment_rms(true);
  return report;
}

cv::Mat InverseWarpMap(const AdaptiveMesh& mesh, const cv::Size& output, cv::Range rows) {
  if (rows == cv::Range::all()) rows = cv::Range(0, output.height);
  cv::Mat map(rows.size(), output.width, CV_32FC2, cv::Scalar(-1e6f, -1e6f));
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector2d p0 = mesh.Deformed(t[0]), p1 = mesh.Deformed(t[1]),
                          p2 = mesh.Deformed(t[2]);
    const double area = SignedArea(p0, p1, p2);
    if (std::abs(area) < 1e-9) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p0.x(), p1.x(), p2.x()}))));
    const int x1 =
        std::min(output.width - 1, static_cast<int>(std::ceil(std::max({p0.x(), p1.x(), p2.x()}))));
    const int y0 =
        std::max(rows.start, static_cast<int>(std::floor(std::min({p0.y(), p1.y(), p2.y()}))));
    const int y1 =
        std::min(rows.end - 1, static_cast<int>(std::ceil(std::max({p0.y(), p1.y(), p2.y()}))));
    const Eigen::Vector2d q0 = mesh.vertices[t[0]], q1 = mesh.vertices[t[1]],
                          q2 = mesh.vertices[t[2]];
    const Eigen::Vector2d* corners[] = {&p0, &p1, &p2};
    for (int y = y0; y <= y1; ++y) {
      // The row's texel centres the triangle can hold: between where its edges cross the row,
      // a texel wider on each side. The test below decides; the barycentric tolerance grows the
      // triangle by a few parts in a billion. A long thin triangle's bounding box holds many
      // times its texels (the mesh follows the lines).
      const double yc = y + 0.5;
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int e = 0; e < 3; ++e) {
        const Eigen::Vector2d &a = *corners[e], &b = *corners[(e + 1) % 3];
        if (yc < std::min(a.y(), b.y()) - 1e-3 || yc > std::max(a.y(), b.y()) + 1e-3) continue;
        const double dy = b.y() - a.y();
        if (std::abs(dy) < 1e-12) {  // along the row
          lo = std::min({lo, a.x(), b.x()}), hi = std::max({hi, a.x(), b.x()});
          continue;
        }
        const double x = a.x() + std::clamp((yc - a.y()) / dy, 0.0, 1.0) * (b.x() - a.x());
        lo = std::min(lo, x), hi = std::max(hi, x);
      }
      if (!(lo <= hi)) continue;
      const int xs = std::max(x0, static_cast<int>(std::floor(lo - 0.5)) - 1),
                xe = std::min(x1, static_cast<int>(std::ceil(hi - 0.5)) + 1);
      auto* out = map.ptr<cv::Vec2f>(y - rows.start);
      for (int x = xs; x <= xe; ++x) {
        const Eigen::Vector2d p(x + 0.5, y + 0.5);
        const double l1 = SignedArea(p0, p, p2) / area, l2 = SignedArea(p0, p1, p) / area,
                     l0 = 1 - l1 - l2;
        if (l0 < -1e-9 || l1 < -1e-9 || l2 < -1e-9) continue;
        const Eigen::Vector2d q = l0 * q0 + l1 * q1 + l2 * q2;
        out[x] = cv::Vec2f(static_cast<float>(q.x()), static_cast<float>(q.y()));
      }
    }
  }
  return map;
}

}  // namespace twintex
