#include "twintex/stitch/pose_refinement.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

#include "twintex/core/progress.h"
#include "twintex/core/subpixel.h"
#include "twintex/scene/undistort.h"

namespace twintex {

std::string PoseRefinementOptions::Check() const {
  if (!(max_shift > 0)) return "registration.pose_max_shift must be positive";
  if (!(shift_prior >= 0)) return "registration.pose_shift_prior must be >= 0";
  if (max_side < 64) return "registration.pose_max_side must be >= 64";
  if (!(sample_step > 0)) return "registration.pose_sample_step must be positive";
  if (passes < 1 || passes > 4) return "registration.pose_passes must be in [1, 4]";
  if (min_edges < 1) return "registration.pose_min_edges must be >= 1";
  if (!(min_agreement >= 0 && min_agreement <= 1) || !(min_agreement_gain >= 0))
    return "registration.pose_min_agreement must be in [0, 1], pose_min_agreement_gain >= 0";
  if (min_tie_points < 1) return "registration.pose_min_tie_points must be >= 1";
  return {};
}

nlohmann::json ToJson(const PoseRefinement& r) {
  const Eigen::Quaterniond q(r.R);
  return {{"view", r.view},
          {"determined", r.determined},
          {"reduction", r.reduction},
          {"edges", r.edges},
          {"samples", r.samples},
          {"dof", r.dof},
          {"single_edge_held", r.single_edge_held},
          {"rotation_deg", r.rotation_deg},
          {"shift_px", r.shift_px},
          {"score_before", r.score_before},
          {"score_after", r.score_after},
          {"informative_edges", r.informative_edges},
          {"informative_fraction", r.informative_fraction},
          {"agreement_before", r.agreement_before},
          {"agreement_after", r.agreement_after},
          {"tie_points", r.tie_points},
          {"tie_error_before_px", r.tie_error_before_px},
          {"tie_error_after_px", r.tie_error_after_px},
          {"refused_by_tie_points", r.refused_by_tie_points},
          {"accepted", r.accepted},
          // The refined pose in COLMAP's convention (images.txt: world to camera).
          {"qvec", {q.w(), q.x(), q.y(), q.z()}},
          {"tvec", {r.t.x(), r.t.y(), r.t.z()}}};
}

namespace {

struct Edge3 {
  Eigen::Vector3d a, b;
  std::vector<int> planes;  // whose boundary it is (indices into the planes)
};

// The pixel of camera coordinates x (in front of the camera) in a pinhole photo of matrix K.
Eigen::Vector2d Pixel(const Eigen::Matrix3d& K, const Eigen::Vector3d& x) {
  return (K * (x / x.z())).head<2>();
}

// Every plane's boundary edges in the world, an edge two planes share once.
std::vector<Edge3> ProxyEdges(const std::vector<Plane>& planes, double tolerance) {
  std::vector<Edge3> out;
  std::map<std::array<int64_t, 6>, size_t> seen;  // -> index into out
  auto key = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
    std::array<int64_t, 6> k;
    for (int i = 0; i < 3; ++i) {
      k[i] = std::llround(p[i] / tolerance);
      k[i + 3] = std::llround(q[i] / tolerance);
    }
    return k;
  };
  for (size_t p = 0; p < planes.size(); ++p) {
    const Plane& plane = planes[p];
    for (const auto& loop : plane.loops)
      for (size_t i = 0; i < loop.size(); ++i) {
        Eigen::Vector3d a = plane.ToWorld(loop[i]), b = plane.ToWorld(loop[(i + 1) % loop.size()]);
        if ((a - b).norm() < tolerance) continue;
        if (std::lexicographical_compare(b.data(), b.data() + 3, a.data(), a.data() + 3))
          std::swap(a, b);
        const auto [it, fresh] = seen.emplace(key(a, b), out.size());
        if (fresh) out.push_back({a, b, {}});
        std::vector<int>& owners = out[it->second].planes;
        if (owners.empty() || owners.back() != static_cast<int>(p))
          owners.push_back(static_cast<int>(p));
      }
  }
  return out;
}

// Fewer edges with a clear peak than this: the rotation alone (6 unknowns need a margin).
constexpr int kPositionMinEdges = 8;

// A visible run of one edge: its 3D samples, in order.
using Run = std::vector<Eigen::Vector3d>;

// The parts of `edges` the camera at `center` sees unoccluded and inside the photo, sampled
// every `step` px of `camera`'s image.
std::vector<Run> VisibleRuns(const std::vector<Edge3>& edges, const Camera& camera,
                             const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                             const RayCaster& occluders, double step,
                             std::vector<size_t>* run_edges) {
  const Eigen::Vector3d center = -R.transpose() * t;
  const Eigen::Matrix3d K = camera.CalibrationMatrix();
  auto pixel = [&](const Eigen::Vector3d& X, Eigen::Vector2d* p) {
    const Eigen::Vector3d x = R * X + t;
    if (!(x.z() > 1e-6)) return false;
    *p = Pixel(K, x);
    return p->x() >= 0 && p->y() >= 0 && p->x() < camera.width && p->y() < camera.height;
  };
  std::vector<Run> runs;
  run_edges->clear();
  for (size_t edge = 0; edge < edges.size(); ++edge) {
    const Edge3& e = edges[edge];
    // Pixel length from the end points in front of the camera (clipped at the image plane).
    const double za = (R * e.a + t).z(), zb = (R * e.b + t).z();
    if (za <= 1e-6 && zb <= 1e-6) continue;
    Eigen::Vector3d a = e.a, b = e.b;
    if (za <= 1e-6) a = e.a + (e.b - e.a) * ((1e-3 - za) / (zb - za));
    if (zb <= 1e-6) b = e.b + (e.a - e.b) * ((1e-3 - zb) / (za - zb));
    const Eigen::Vector2d pa = Pixel(K, R * a + t), pb = Pixel(K, R * b + t);
    const double length = std::min((pa - pb).norm(), 4.0 * (camera.width + camera.height));
    const int n = std::max(2, static_cast<int>(std::ceil(length / step)) + 1);
    Run run;
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector3d X = a + (b - a) * (double(k) / n);
      Eigen::Vector2d p;
      bool ok = pixel(X, &p);
      if (ok) {
        const Eigen::Vector3d d = X - center;
        const double dist = d.norm();
        ok = !occluders.Occluded(center.cast<float>(), (d / dist).cast<float>(), 0.f,
                                 static_cast<float>(dist * (1 - 1e-3)));
      }
      if (ok) run.push_back(X);
      if ((!ok || k == n) && !run.empty()) {
        if (run.size() >= 3) runs.push_back(std::move(run)), run_edges->push_back(edge);
        run.clear();
      }
    }
  }
  return runs;
}

// Per projected edge (a -> b, px): the offset along its normal, within +-radius px, where the
// mean gradient across it peaks; NaN where that peak is below `min_gradient` (no clear edge).
std::vector<double> EdgePeaks(const cv::Mat& gx, const cv::Mat& gy,
                              const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& edges,
                              double radius, double min_gradient) {
  constexpr double kStep = 0.5;
  const int n = static_cast<int>(std::ceil(radius / kStep));
  std::vector<double> peaks(edges.size(), std::nan(""));
  for (size_t e = 0; e < edges.size(); ++e) {
    const auto& [a, b] = edges[e];
    const double length = (b - a).norm();
    if (length < 1e-9) continue;
    const Eigen::Vector2d dir = (b - a) / length, normal(-dir.y(), dir.x());
    const int m = std::max(2, static_cast<int>(length / 1.5));
    std::vector<double> profile(2 * n + 1, 0.0);
    for (int o = -n; o <= n; ++o) {
      double sum = 0;
      int count = 0;
      for (int k = 0; k < m; ++k) {
        const Eigen::Vector2d p = a + (b - a) * ((k + 0.5) / m) + normal * (o * kStep);
        const double x = p.x() - 0.5, y = p.y() - 0.5;
        if (!(x >= 0 && y >= 0 && x < gx.cols - 1 && y < gx.rows - 1)) continue;
        sum += std::abs(BilinearAt(gx, x, y) * normal.x() + BilinearAt(gy, x, y) * normal.y());
        ++count;
      }
      profile[o + n] = count >= m / 2 ? sum / count : 0;
    }
    const int best =
        static_cast<int>(std::max_element(profile.begin(), profile.end()) - profile.begin());
    if (profile[best] < min_gradient) continue;
    double offset = best - n;
    if (best > 0 && best < 2 * n)
      offset += ParabolaPeakOffset(profile[best - 1], profile[best], profile[best + 1]);
    peaks[e] = offset * kStep;
  }
  return peaks;
}

Eigen::Matrix3d Rotation(const Eigen::Vector3d& w) {
  const double a = w.norm();
  return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// The camera-frame rotation dR that moves the projections of `x` (camera coordinates) onto
// `target` (px), least squares (Gauss-Newton, numeric Jacobian).
Eigen::Matrix3d FitRotation(const std::vector<Eigen::Vector3d>& x,
                            const std::vector<Eigen::Vector2d>& target, const Eigen::Matrix3d& K) {
  auto project = [&](const Eigen::Matrix3d& dR, const Eigen::Vector3d& p) {
    return Pixel(K, dR * p);
  };
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  for (int it = 0; it < 6; ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    const Eigen::Matrix3d R0 = Rotation(w);
    std::array<Eigen::Matrix3d, 3> Rh;
    constexpr double h = 1e-7;
    for (int j = 0; j < 3; ++j) Rh[j] = Rotation(w + h * Eigen::Vector3d::Unit(j));
    for (size_t k = 0; k < x.size(); ++k) {
      const Eigen::Vector2d p = project(R0, x[k]);
      Eigen::Matrix<double, 2, 3> J;
      for (int j = 0; j < 3; ++j) J.col(j) = (project(Rh[j], x[k]) - p) / h;
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * (p - target[k]);
    }
    JtJ.diagonal().array() += 1e-9 * JtJ.trace() + 1e-12;
    const Eigen::Vector3d delta = -JtJ.ldlt().solve(Jtr);
    w += delta;
    if (delta.norm() < 1e-10) break;
  }
  return Rotation(w);
}

// The camera-frame motion x -> dR x + dt that moves each projection p_k of x_k along n_k by
// offset_k px (point to line, Huber weights at 1 px); Gauss-Newton, numeric Jacobian. The
// position is damped: with edges at one depth it trades against the rotation.
void FitPose(const std::vector<Eigen::Vector3d>& x, const std::vector<Eigen::Vector2d>& p,
             const std::vector<Eigen::Vector2d>& n, const std::vector<double>& offset,
             const Eigen::Matrix3d& K, Eigen::Matrix3d* dR, Eigen::Vector3d* dt) {
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  auto residual = [&](const Vector6d& q, size_t k) {
    const Eigen::Vector3d y = Rotation(q.head<3>()) * x[k] + q.tail<3>();
    return (Pixel(K, y) - p[k]).dot(n[k]) - offset[k];
  };
  double depth = 0;
  for (const Eigen::Vector3d& v : x) depth += v.z();
  depth /= x.size();
  Vector6d q = Vector6d::Zero();
  for (int it = 0; it < 5; ++it) {
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
    Vector6d Jtr = Vector6d::Zero();
    for (size_t k = 0; k < x.size(); ++k) {
      const double r = residual(q, k);
      Vector6d J;
      for (int j = 0; j < 6; ++j) {
        Vector6d h = q;
        const double step = j < 3 ? 1e-7 : 1e-7 * depth;
        h[j] += step;
        J[j] = (residual(h, k) - r) / step;
      }
      const double w = std::abs(r) <= 1 ? 1 : 1 / std::abs(r);
      JtJ += w * J * J.transpose();
      Jtr += w * J * r;
    }
    // Damping: a position change of 1 % of the mean depth costs what 1 px of residual does on
    // 1 % of the samples.
    const double lambda = 1e-2 * x.size() / std::pow(1e-2 * depth, 2) * 1e-2;
    for (int j = 3; j < 6; ++j) JtJ(j, j) += lambda;
    JtJ.diagonal().array() += 1e-9 * JtJ.trace() + 1e-12;
    const Vector6d delta = -JtJ.ldlt().solve(Jtr);
    q += delta;
    if (delta.head<3>().norm() < 1e-10 && delta.tail<3>().norm() < 1e-10 * depth) break;
  }
  *dR = Rotation(q.head<3>());
  *dt = q.tail<3>();
}

// Median reprojection error (px) of the view's tie points with rotation R and translation t.
double MedianTieError(const View& view, const Camera& camera, const Eigen::Matrix3d& R,
                      const Eigen::Vector3d& t,
                      const std::unordered_map<int64_t, Eigen::Vector3d>& points, size_t* count) {
  View posed = view;
  posed.R = R;
  posed.t = t;
  std::vector<double> errors;
  for (const View::Point2D& ob : view.points2d) {
    if (ob.point3d_id < 0) continue;
    const auto it = points.find(ob.point3d_id);
    if (it == points.end()) continue;
    const auto px = posed.Project(camera, it->second);
    if (px) errors.push_back((*px - ob.xy).norm());
  }
  *count = errors.size();
  if (errors.empty()) return 0;
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

// The photo at `reduction`: decoded at it, or (`from_full`) the full-size photo of the cache
// reduced here by area averaging, as a reduced JPEG decode averages (libjpeg's scaled IDCT).
std::shared_ptr<const PhotoCache::Photo> ReducedPhoto(PhotoCache* photos, const Camera& full,
                                                      size_t index, int reduction, bool from_full) {
  if (!from_full || reduction == 1) return photos->Get(index, reduction);
  const auto whole = photos->Get(index, 1);
  auto photo = std::make_shared<PhotoCache::Photo>();
  const cv::Size size((whole->image.cols + reduction - 1) / reduction,
                      (whole->image.rows + reduction - 1) / reduction);
  cv::resize(whole->image, photo->image, size, 0, 0, cv::INTER_AREA);
  if (!whole->usable.empty()) photo->usable = ReducedUsableMask(whole->usable, size);
  photo->camera = ReducedPinhole(full, size);
  return photo;
}

PoseRefinement RefineView(View* view, const Camera& full, const std::vector<Edge3>& edges,
                          const RayCaster& occluders, PhotoCache* photos, size_t index,
                          bool from_full, const EdgeRegistrationOptions& registration,
                          const PoseRefinementOptions& o,
                          const std::unordered_map<int64_t, Eigen::Vector3d>& points) {
  PoseRefinement out;
  out.view = view->name;
  out.R = view->R, out.t = view->t;
  while (out.reduction < 8 && std::max(full.width, full.height) / out.reduction > o.max_side)
    out.reduction *= 2;
  const auto photo = ReducedPhoto(photos, full, index, out.reduction, from_full);
  const Camera& camera = photo->camera;
  const Eigen::Matrix3d K = camera.CalibrationMatrix();
  std::vector<size_t> run_edges;  // per run, its edge
  const std::vector<Run> runs =
      VisibleRuns(edges, camera, view->R, view->t, occluders, o.sample_step, &run_edges);
  out.edges = static_cast<int>(runs.size());
  if (runs.empty()) return out;
  cv::Mat gray;
  cv::cvtColor(photo->image, gray, cv::COLOR_BGR2GRAY);
  // Masked pixels (View::mask_path) are no edge evidence: nor are those whose gradient (a
  // sigma 1 Gaussian, then Sobel) reads one.
  cv::Mat all(gray.size(), CV_8UC1, cv::Scalar(255));
  if (!photo->usable.empty())
    cv::erode(photo->usable, all, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)));
  const EdgeGradient gradient = ComputeEdgeGradient(gray, photo->usable.empty() ? cv::Mat() : all);
  const cv::Mat &gx = gradient.gx, &gy = gradient.gy;
  const double s0 = gradient.mean;
  Eigen::Matrix3d R = view->R;
  Eigen::Vector3d t = view->t;
  auto project = [&](const Eigen::Vector3d& X) { return Pixel(K, R * X + t); };
  std::vector<Eigen::Vector2d> before;
  for (const Run& run : runs)
    for (const Eigen::Vector3d& X : run) before.push_back(project(X));
  for (int pass = 0; pass < o.passes; ++pass) {
    // B_i of the edge registration: the projected runs (straight: the photo is undistorted).
    std::vector<BoundaryEdge> projected;
    for (const Run& run : runs) projected.push_back({{project(run.front()), project(run.back())}});
    EdgeRegistrationOptions eo = registration;
    eo.max_shift = std::max(2.0, (pass == 0 ? o.max_shift : 3.0) / out.reduction);
    eo.single_edge_max_shift = registration.single_edge_max_shift / out.reduction;
    eo.shift_prior = o.shift_prior;
    if (pass > 0) eo.max_rotation_deg = eo.rotation_step_deg, eo.rotation_step_deg /= 4;
    const EdgeRegistration reg = RegisterToBoundaryEdges(gradient, all, all, projected, eo);
    if (pass == 0) {
      out.samples = reg.samples, out.dof = reg.dof, out.score_before = reg.score_identity;
      out.single_edge_held = reg.single_edge_held;
    }
    if (!reg.determined) break;
    out.determined = true;
    out.score_after = reg.score;
    if (reg.transform.t.norm() < 1e-6 && std::abs(reg.transform.AngleDeg()) < 1e-9) break;
    // The registration maps the photo's content onto the predicted edges; its inverse takes a
    // predicted edge point to where the photo shows it.
    const Rigid2 S = reg.transform.Inverse();
    std::vector<Eigen::Vector3d> x;
    std::vector<Eigen::Vector2d> target;
    for (const Run& run : runs)
      for (const Eigen::Vector3d& X : run) x.push_back(R * X + t), target.push_back(S(project(X)));
    const Eigen::Matrix3d dR = FitRotation(x, target, K);
    R = dR * R;  // about the camera centre: C = -R^T t stays
    t = dR * t;
  }
  if (!out.determined) return out;
  // Position as well (6 degrees of freedom): each edge's own gradient peak within a few px of
  // where the pose puts it, the pose fitted to them (point to line, robust). A rotation cannot
  // undo a position error, whose parallax differs between near and far edges.
  for (int it = 0; it < o.position_iterations; ++it) {
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> current;
    for (const Run& run : runs) current.emplace_back(project(run.front()), project(run.back()));
    const std::vector<double> peaks = EdgePeaks(gx, gy, current, 3, registration.min_contrast * s0);
    std::vector<Eigen::Vector3d> x;
    std::vector<Eigen::Vector2d> p, n;
    std::vector<double> offset;
    int peaked = 0;
    for (double v : peaks) peaked += !std::isnan(v);
    if (peaked < kPositionMinEdges) break;
    for (size_t e = 0; e < runs.size(); ++e) {
      if (std::isnan(peaks[e])) continue;
      const Eigen::Vector2d dir = (current[e].second - current[e].first).normalized();
      for (const Eigen::Vector3d& X : runs[e]) {
        x.push_back(R * X + t), p.push_back(project(X));
        n.emplace_back(-dir.y(), dir.x()), offset.push_back(peaks[e]);
      }
    }
    Eigen::Matrix3d dR;
    Eigen::Vector3d dt;
    FitPose(x, p, n, offset, K, &dR, &dt);
    R = dR * R;
    t = dR * t + dt;
  }
  // Verification: each edge on its own (its gradient peak across it), against where the
  // original and the refined pose put it.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> original;
  std::vector<double> predicted;
  {
    size_t k = 0;
    for (const Run& run : runs) {
      const Eigen::Vector2d a = before[k], b = before[k + run.size() - 1];
      const Eigen::Vector2d dir = (b - a).normalized(), normal(-dir.y(), dir.x());
      double moved = 0;
      for (const Eigen::Vector3d& X : run) moved += (project(X) - before[k++]).dot(normal);
      original.emplace_back(a, b);
      predicted.push_back(moved / run.size());
    }
  }
  const std::vector<double> peaks =
      EdgePeaks(gx, gy, original, o.max_shift / out.reduction, registration.min_contrast * s0);
  double total = 0, informative = 0, agree_before = 0, agree_after = 0;
  int informative_edges = 0;
  const double tolerance = std::max(1.0, 1.0 / out.reduction);
  // The same per plane of each edge, with the length in full-size pixels.
  std::map<int, std::array<double, 3>> per_plane;  // informative, agreeing before, after
  for (size_t e = 0; e < original.size(); ++e) {
    const double length = (original[e].second - original[e].first).norm();
    total += length;
    if (std::isnan(peaks[e])) continue;
    const bool before_agrees = std::abs(peaks[e]) <= tolerance,
               after_agrees = std::abs(peaks[e] - predicted[e]) <= tolerance;
    informative += length, ++informative_edges;
    agree_before += before_agrees ? length : 0;
    agree_after += after_agrees ? length : 0;
    for (const int plane : edges[run_edges[e]].planes) {
      std::array<double, 3>& sums = per_plane[plane];
      const double full_length = length * out.reduction;
      sums[0] += full_length;
      sums[1] += before_agrees ? full_length : 0;
      sums[2] += after_agrees ? full_length : 0;
    }
  }
  out.informative_fraction = total > 0 ? informative / total : 0;
  out.agreement_before = informative > 0 ? agree_before / informative : 0;
  out.agreement_after = informative > 0 ? agree_after / informative : 0;
  out.informative_edges = informative_edges;
  out.accepted = informative_edges >= o.min_edges && out.agreement_after >= o.min_agreement &&
                 out.agreement_after >= out.agreement_before + o.min_agreement_gain;
  double moved = 0;
  size_t k = 0;
  for (const Run& run : runs)
    for (const Eigen::Vector3d& X : run) moved += (project(X) - before[k++]).norm();
  out.shift_px = moved / std::max<size_t>(1, k) * out.reduction;
  out.rotation_deg = Eigen::AngleAxisd(R * view->R.transpose()).angle() * 180 / M_PI;
  if (out.accepted && o.check_tie_points) {
    size_t n = 0;
    const double before = MedianTieError(*view, full, view->R, view->t, points, &n);
    const double after = MedianTieError(*view, full, R, t, points, &n);
    if (static_cast<int>(n) >= o.min_tie_points) {
      out.tie_points = n;
      out.tie_error_before_px = before;
      out.tie_error_after_px = after;
      out.refused_by_tie_points = after > before;
      out.accepted = !out.refused_by_tie_points;
    }
  }
  for (const auto& [plane, sums] : per_plane)
    out.plane_edges.push_back({plane, sums[0], out.accepted ? sums[2] : sums[1]});
  if (!out.accepted) return out;
  view->R = out.R = R;
  view->t = out.t = t;
  return out;
}

}  // namespace

std::vector<PoseRefinement> RefinePoses(Scene* scene, const std::vector<Plane>& planes,
                                        const RayCaster& occluders,
                                        const std::vector<bool>& excluded, PhotoCache* photos,
                                        const EdgeRegistrationOptions& registration,
                                        const PoseRefinementOptions& o) {
  double extent = 0;
  for (const Plane& p : planes) extent = std::max(extent, (p.max - p.min).norm());
  const std::vector<Edge3> edges = ProxyEdges(planes, std::max(1e-9, 1e-6 * extent));
  std::vector<size_t> todo;
  for (size_t i = 0; i < scene->views.size(); ++i)
    if (!excluded[i] && !scene->views[i].image_path.empty()) todo.push_back(i);
  std::unordered_map<int64_t, Eigen::Vector3d> points;
  for (const Point3D& p : scene->points3d) points[static_cast<int64_t>(p.id)] = p.xyz;
  // Where every photo fits the cache at full size, the refinement takes them at full size and
  // reduces them itself (the planes then find them decoded: each photo is decoded once), rather
  // than decoding each at its reduction and again at the planes'.
  const bool from_full = photos->HoldsEveryPhoto(excluded);
  std::vector<PoseRefinement> out(todo.size());
  Progress progress("texture: poses", todo.size(), "photos");
  tbb::parallel_for(size_t(0), todo.size(), [&](size_t k) {
    View& view = scene->views[todo[k]];
    out[k] = RefineView(&view, scene->CameraOf(view), edges, occluders, photos, todo[k], from_full,
                        registration, o, points);
    out[k].view_index = todo[k];
    out[k].t = scene->WorldTranslation(view);
    progress.Step();
  });
  // Photos decoded at the refinement's own reduction: the planes ask for theirs (castle-P19
  // reused none of its 16), and held on, these would only add to the plane stage's peak.
  if (!from_full) photos->Clear();
  return out;
}

}  // namespace twintex
