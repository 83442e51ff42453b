#include "twintex/core/triangulate.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <queue>

namespace twintex {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<uint32_t, K>;
struct FaceInfo {
  int nesting = -1;
};
using Fbi = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
}  // namespace

std::vector<std::array<uint32_t, 3>> TriangulatePolygon(
    const std::vector<Eigen::Vector3d>& corners) {
  std::vector<std::array<uint32_t, 3>> tris;
  const size_t n = corners.size();
  if (n < 3) return tris;
  if (n == 3) return {{0, 1, 2}};
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) normal += corners[i].cross(corners[(i + 1) % n]);
  if (normal.norm() == 0) return tris;
  normal.normalize();
  const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
  CDT cdt;
  std::vector<CDT::Vertex_handle> handles(n);
  if (n <= 64) {
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = corners[i];
      handles[i] = cdt.insert(K::Point_2(p.dot(u), p.dot(v)));
      handles[i]->info() = static_cast<uint32_t>(i);
    }
  } else {
    // Many corners: inserted at once, in CGAL's spatial order. One by one along the boundary,
    // each corner of a convex arc falls outside the hull so far and costs a walk around it
    // (a million corners took minutes); small polygons keep the one-by-one order and so the
    // same diagonals.
    std::vector<std::pair<K::Point_2, uint32_t>> points(n);
    for (size_t i = 0; i < n; ++i)
      points[i] = {K::Point_2(corners[i].dot(u), corners[i].dot(v)), static_cast<uint32_t>(i)};
    cdt.insert(points.begin(), points.end());
    for (auto vh = cdt.finite_vertices_begin(); vh != cdt.finite_vertices_end(); ++vh)
      handles[vh->info()] = vh;
    for (size_t i = 0; i < n; ++i)  // duplicate corners share their first twin's vertex
      if (handles[i] == CDT::Vertex_handle()) handles[i] = cdt.insert(points[i].first);
  }
  for (size_t i = 0; i < n; ++i)
    if (handles[i] != handles[(i + 1) % n]) cdt.insert_constraint(handles[i], handles[(i + 1) % n]);
  // Mark faces inside the polygon by flood fill across constraints (nesting level parity).
  std::queue<std::pair<CDT::Face_handle, int>> queue;
  queue.push({cdt.infinite_face(), 0});
  while (!queue.empty()) {
    auto [f, level] = queue.front();
    queue.pop();
    if (f->info().nesting != -1) continue;
    f->info().nesting = level;
    for (int i = 0; i < 3; ++i) {
      CDT::Face_handle g = f->neighbor(i);
      if (g->info().nesting != -1) continue;
      queue.push({g, cdt.is_constrained(CDT::Edge(f, i)) ? level + 1 : level});
    }
  }
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (f->info().nesting % 2 != 1) continue;
    std::array<uint32_t, 3> t = {f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
    // CGAL faces are counter-clockwise in (u, v), i.e. along +normal: same as the polygon.
    tris.push_back(t);
  }
  return tris;
}

}  // namespace twintex
