#include "twintex/planes/plane.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "twintex/core/polygon2.h"

namespace twintex {
namespace {

double SignedArea(const std::vector<Eigen::Vector2d>& loop) {
  double a = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const auto& p = loop[i];
    const auto& q = loop[(i + 1) % loop.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

// Drops vertices where the boundary turns by less than `deg` (collinear runs): passes over the
// loop until none is dropped. A circular linked list, so that a finely sampled arc of n corners
// costs O(n) per pass, not O(n^2); the order of the tests is that of erasing from a vector while
// walking it (the corner that moves into a dropped one's place waits for the next pass).
std::vector<Eigen::Vector2d> MergeCollinear(const std::vector<Eigen::Vector2d>& loop, double deg) {
  const size_t n = loop.size();
  std::vector<size_t> next(n), prev(n);
  for (size_t i = 0; i < n; ++i) next[i] = (i + 1) % n, prev[i] = (i + n - 1) % n;
  size_t head = 0, size = n;
  bool changed = true;
  const double sin_tol = std::sin(deg * M_PI / 180);
  while (changed && size > 3) {
    changed = false;
    size_t at = head;
    for (size_t pos = 0; pos < size && size > 3; ++pos) {
      const auto& a = loop[prev[at]];
      const auto& b = loop[at];
      const auto& c = loop[next[at]];
      const Eigen::Vector2d e1 = b - a, e2 = c - b;
      const double l1 = e1.norm(), l2 = e2.norm();
      const double cross = e1.x() * e2.y() - e1.y() * e2.x();
      if (l1 < 1e-12 || l2 < 1e-12 || (std::abs(cross) <= sin_tol * l1 * l2 && e1.dot(e2) > 0)) {
        const size_t after = next[at];
        next[prev[at]] = after;
        prev[after] = prev[at];
        if (at == head) head = after;
        --size;
        changed = true;
        at = next[after];
      } else {
        at = next[at];
      }
    }
  }
  std::vector<Eigen::Vector2d> out;
  out.reserve(size);
  for (size_t k = 0, at = head; k < size; ++k, at = next[at]) out.push_back(loop[at]);
  return out;
}

}  // namespace

std::string PlaneOptions::Check() const {
  if (!(normal_cos > 0 && normal_cos <= 1)) return "planes.normal_cos must be in (0, 1]";
  if (!(distance_factor >= 0)) return "planes.distance_factor must be >= 0";
  if (!(collinear_deg >= 0 && collinear_deg < 45)) return "planes.collinear_deg must be in [0, 45)";
  return {};
}

bool Plane::Contains(const Eigen::Vector2d& ab) const {
  if (loops.empty() || !PointInPolygon(loops[0], ab)) return false;
  for (size_t i = 1; i < loops.size(); ++i)
    if (PointInPolygon(loops[i], ab)) return false;
  return true;
}

std::vector<Plane> SegmentPlanes(const PolygonMesh& mesh, const Eigen::Vector3d& up_in,
                                 const PlaneOptions& options) {
  const std::string problem = options.Check();
  if (!problem.empty()) throw std::invalid_argument("PlaneOptions: " + problem);
  const size_t nf = mesh.NumFaces();
  const double diag = mesh.Bounds().Diagonal();
  const double max_dist = options.distance_factor * diag;
  // Weld duplicate vertices so that faces sharing a position are adjacent.
  std::map<std::array<long long, 3>, uint32_t> weld;
  std::vector<uint32_t> id(mesh.vertices.size());
  const double q = std::max(diag, 1e-9) * 1e-9;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& p = mesh.vertices[i];
    const std::array<long long, 3> key = {std::llround(p.x() / q), std::llround(p.y() / q),
                                          std::llround(p.z() / q)};
    id[i] = weld.emplace(key, static_cast<uint32_t>(weld.size())).first->second;
  }
  // Undirected edge -> faces (non-manifold edges have more than two).
  std::unordered_map<uint64_t, std::vector<uint32_t>> edge_faces;
  auto key = [](uint32_t a, uint32_t b) {
    return (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
  };
  std::vector<Eigen::Vector3d> normal(nf);
  std::vector<double> area(nf);
  for (size_t f = 0; f < nf; ++f) {
    const Eigen::Vector3d an = mesh.FaceAreaNormal(f);
    area[f] = an.norm();
    normal[f] = area[f] > 0 ? Eigen::Vector3d(an / area[f]) : Eigen::Vector3d::Zero();
    const auto face = mesh.Face(f);
    for (size_t i = 0; i < face.size(); ++i)
      edge_faces[key(id[face[i]], id[face[(i + 1) % face.size()]])].push_back(
          static_cast<uint32_t>(f));
  }
  std::vector<uint32_t> order(nf);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return area[a] > area[b]; });
  std::vector<int> region(nf, -1);
  std::vector<Plane> planes;
  const Eigen::Vector3d up = up_in.normalized();
  for (uint32_t seed : order) {
    if (region[seed] >= 0 || area[seed] == 0) continue;
    const int r = static_cast<int>(planes.size());
    Plane plane;
    plane.id = r;
    Eigen::Vector3d nsum = normal[seed] * area[seed];
    Eigen::Vector3d csum = Eigen::Vector3d::Zero();
    for (uint32_t v : mesh.Face(seed)) csum += mesh.vertices[v] / mesh.FaceSize(seed) * area[seed];
    double asum = area[seed];
    std::queue<uint32_t> queue;
    queue.push(seed);
    region[seed] = r;
    while (!queue.empty()) {
      const uint32_t f = queue.front();
      queue.pop();
      plane.faces.push_back(f);
      const Eigen::Vector3d n = nsum.normalized();
      const double d = n.dot(csum / asum);
      const auto face = mesh.Face(f);
      for (size_t i = 0; i < face.size(); ++i)
        for (uint32_t g : edge_faces[key(id[face[i]], id[face[(i + 1) % face.size()]])]) {
          if (region[g] >= 0 || area[g] == 0 || normal[g].dot(n) < options.normal_cos) continue;
          bool near = true;
          for (uint32_t v : mesh.Face(g)) near &= std::abs(n.dot(mesh.vertices[v]) - d) <= max_dist;
          if (!near) continue;
          region[g] = r;
          nsum += normal[g] * area[g];
          Eigen::Vector3d c = Eigen::Vector3d::Zero();
          for (uint32_t v : mesh.Face(g)) c += mesh.vertices[v];
          csum += c / mesh.FaceSize(g) * area[g];
          asum += area[g];
          queue.push(g);
        }
    }
    // Least-squares plane through the region's vertices (area-weighted by face), oriented like
    // the faces.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double wsum = 0;
    for (uint32_t f : plane.faces)
      for (uint32_t v : mesh.Face(f)) mean += area[f] * mesh.vertices[v], wsum += area[f];
    mean /= wsum;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (uint32_t f : plane.faces)
      for (uint32_t v : mesh.Face(f)) {
        const Eigen::Vector3d d = mesh.vertices[v] - mean;
        cov += area[f] * d * d.transpose();
      }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d n = eig.eigenvectors().col(0);
    if (n.dot(nsum) < 0) n = -n;
    plane.normal = n;
    plane.offset = n.dot(mean);
    // Frame.
    if (std::abs(n.dot(up)) < 0.9) {
      plane.u = up.cross(n).normalized();
    } else {
      double best = -1;
      for (uint32_t f : plane.faces) {
        const auto face = mesh.Face(f);
        for (size_t i = 0; i < face.size(); ++i) {
          const Eigen::Vector3d e =
              mesh.vertices[face[(i + 1) % face.size()]] - mesh.vertices[face[i]];
          const Eigen::Vector3d ep = e - n * n.dot(e);
          if (ep.norm() > best) best = ep.norm(), plane.u = ep.normalized();
        }
      }
    }
    plane.v = n.cross(plane.u);
    plane.origin = mean - n * (n.dot(mean) - plane.offset);
    // Boundary: directed edges used once by the region's faces.
    std::map<uint64_t, int> count;
    for (uint32_t f : plane.faces) {
      const auto face = mesh.Face(f);
      for (size_t i = 0; i < face.size(); ++i)
        ++count[key(id[face[i]], id[face[(i + 1) % face.size()]])];
    }
    std::multimap<uint32_t, std::pair<uint32_t, Eigen::Vector3d>>
        next;  // from -> (to, position of to)
    std::map<uint32_t, Eigen::Vector3d> position;
    for (uint32_t f : plane.faces) {
      const auto face = mesh.Face(f);
      for (size_t i = 0; i < face.size(); ++i) {
        const uint32_t a = id[face[i]], b = id[face[(i + 1) % face.size()]];
        position[a] = mesh.vertices[face[i]];
        if (count[key(a, b)] == 1)
          next.emplace(a, std::make_pair(b, mesh.vertices[face[(i + 1) % face.size()]]));
      }
    }
    while (!next.empty()) {
      std::vector<Eigen::Vector2d> loop;
      const uint32_t start = next.begin()->first;
      uint32_t at = start;
      for (size_t guard = 0; guard <= mesh.face_vertices.size(); ++guard) {
        auto it = next.find(at);
        if (it == next.end()) break;
        loop.push_back(plane.ToPlane(position[at]));
        at = it->second.first;
        next.erase(it);
        if (at == start) break;
      }
      if (loop.size() >= 3) loop = MergeCollinear(loop, options.collinear_deg);
      if (loop.size() >= 3 && std::abs(SignedArea(loop)) > 0)
        plane.loops.push_back(std::move(loop));
    }
    // Outer loop first (largest |area|), counter-clockwise; holes clockwise.
    std::sort(plane.loops.begin(), plane.loops.end(), [](const auto& a, const auto& b) {
      return std::abs(SignedArea(a)) > std::abs(SignedArea(b));
    });
    for (size_t i = 0; i < plane.loops.size(); ++i) {
      const bool ccw = SignedArea(plane.loops[i]) > 0;
      if ((i == 0) != ccw) std::reverse(plane.loops[i].begin(), plane.loops[i].end());
    }
    plane.area = 0;
    for (const auto& l : plane.loops) plane.area += SignedArea(l);
    plane.min = Eigen::Vector2d::Constant(1e300);
    plane.max = Eigen::Vector2d::Constant(-1e300);
    for (const auto& l : plane.loops)
      for (const auto& p : l) plane.min = plane.min.cwiseMin(p), plane.max = plane.max.cwiseMax(p);
    planes.push_back(std::move(plane));
  }
  return planes;
}

}  // namespace twintex
