// Refinement of each photo's orientation to the proxy's edges. Not in the paper, which registers
// every photo to every plane on its own (ICP, §5.2). Calibration error belongs to the photo, not
// to the plane: the photo's rotation is searched (stitch/edge_registration's exhaustive search,
// in the photo's own pixels) so that the image gradient across all proxy edges it sees is
// largest. One plane's edges alone cannot tell its boundary from a band running parallel to it
// (a cornice under a roof's eave); the photo's other edges can. Per-plane registration then
// only corrects what is left (the proxy's gap to the building, parallax of a position error).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "twintex/planes/plane.h"
#include "twintex/scene/photo_cache.h"
#include "twintex/scene/ray_caster.h"
#include "twintex/scene/scene.h"
#include "twintex/stitch/edge_registration.h"

namespace twintex {

struct PoseRefinementOptions {
  bool enabled = true;    // registration.refine_poses
  double max_shift = 30;  // registration.pose_max_shift: search radius, px of the full photo
  // registration.pose_shift_prior: as registration.shift_prior, for the photo's search (the
  // whole photo's edges leave fewer near-equal maxima than one plane's; 3 held back 0.77 deg
  // errors on the synthetic building).
  double shift_prior = 1;
  // The photo is decoded at the reduction (1, 2, 4, 8) that brings its longer side to at most
  // this many pixels.
  int max_side = 2000;
  double sample_step = 2;  // px along a projected edge between visibility tests
  int passes = 2;          // the second pass searches +-3 px around the first's result
  // registration.pose_position_iterations: then rotation and position from each edge's own
  // gradient peak within 3 px (0: the rotation alone).
  int position_iterations = 3;
  // registration.pose_min_agreement: the refined pose is taken only where at least this
  // fraction of the clearly visible edge length agrees with it (PoseRefinement::agreement_after)
  // and pose_min_agreement_gain more than agreed with the original pose. Elsewhere (a proxy
  // that departs from the building, a close photo whose error is its position) the photo keeps
  // its pose and per-plane registration does what it can.
  double min_agreement = 0.5;
  int min_edges = 6;  // registration.pose_min_edges: edges with a clear peak, at least
  double min_agreement_gain = 0.1;
  // registration.pose_tie_points: a refined pose is also refused where the photo's own tie
  // points (COLMAP points3D observed in it) reproject worse with it than with the original
  // pose: the proxy's edges then pull the photo away from where the other photos put it (a
  // modelled proxy is off by decimetres; the photos are calibrated to each other). Needs at
  // least pose_min_tie_points observations; with fewer (or a calibration without points) only
  // the edge criteria decide.
  bool check_tie_points = true;
  int min_tie_points = 20;
  std::string Check() const;
};

struct PoseRefinement {
  size_t view_index = 0;  // into Scene::views
  std::string view;
  bool determined = false;  // false: too few proxy edges seen; the pose is unchanged
  int reduction = 1;
  int edges = 0;       // visible runs of proxy edges searched
  size_t samples = 0;  // of the first pass
  int dof = 0;         // of the first pass (EdgeRegistration::dof)
  bool single_edge_held = false;
  double rotation_deg = 0;  // of the correction
  double shift_px = 0;      // mean displacement of the edge samples, full-resolution px
  double score_before = 0, score_after = 0;  // EdgeRegistration scores, first and last pass
  // Of the length of the edges with a clear peak of gradient across them (within the search
  // radius): the fraction whose peak lies within 1 px of where the original pose / the refined
  // pose puts the edge.
  int informative_edges = 0;
  double informative_fraction = 0, agreement_before = 0, agreement_after = 0;
  // The photo's tie points: how many, and their median reprojection error (px) with the
  // original and the refined pose (0 observations: not checked).
  size_t tie_points = 0;
  double tie_error_before_px = 0, tie_error_after_px = 0;
  bool refused_by_tie_points = false;
  bool accepted = false;  // the refined pose was taken
  // Per plane (index into RefinePoses' planes) whose boundary edges the photo sees: the length
  // (px) of those edges with a clear gradient peak across them, and of those whose peak lies
  // within 1 px of where the pose the photo keeps (refined or original) puts them.
  struct PlaneEdges {
    int plane = 0;
    double informative = 0, agreeing = 0;
  };
  std::vector<PlaneEdges> plane_edges;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // the refined pose, world to camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// Rotates the views not `excluded` about their centres. `planes` give the edges (their loops
// B_i); `occluders` decides which parts of an edge a photo sees. Where `photos` holds every
// photo at full size it takes them from there and leaves them for the planes; else it decodes
// them at its own reduction and clears the cache when done.
std::vector<PoseRefinement> RefinePoses(Scene* scene, const std::vector<Plane>& planes,
                                        const RayCaster& occluders,
                                        const std::vector<bool>& excluded, PhotoCache* photos,
                                        const EdgeRegistrationOptions& registration,
                                        const PoseRefinementOptions& options);

nlohmann::json ToJson(const PoseRefinement& r);

}  // namespace twintex
