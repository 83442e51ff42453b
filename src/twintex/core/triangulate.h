// Triangulation of planar polygons (for GLB output and rendering).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace twintex {

// Triangulates a simple polygon (ordered corners, possibly non-convex) lying close to a plane.
// Returns triangles as indices into `corners`, oriented like the polygon (same Newell normal).
// Uses a constrained Delaunay triangulation (CGAL) of the polygon projected onto its plane.
std::vector<std::array<uint32_t, 3>> TriangulatePolygon(
    const std::vector<Eigen::Vector3d>& corners);

}  // namespace twintex
