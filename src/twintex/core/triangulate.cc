#include "twintex/core/triangulate.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <Eigen/Geometry>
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

std::vector<std::array<uint32_t, 3>> TriangulatePolygon(const std::vector<Eigen::Vector3d>& corners) {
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
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = corners[i];
    handles[i] = cdt.insert(K::Point_2(p.dot(u), p.dot(v)));
    handles[i]->info() = static_cast<uint32_t>(i);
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
