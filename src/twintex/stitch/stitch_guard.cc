#include "twintex/stitch/stitch_guard.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace twintex {

std::string StitchGuardOptions::Check() const {
  if (window < 3 || window > 63) return "stitch.guard_window must be 3..63";
  if (min_texels < 0) return "stitch.guard_min_texels must be >= 0";
  if (!(min_gain >= 0 && min_gain < 1)) return "stitch.guard_min_gain must be in [0, 1)";
  if (!(warp_slack >= 0 && warp_slack <= 2)) return "stitch.guard_warp_slack must be in [0, 2]";
  return {};
}

nlohmann::json StitchGuardResult::ToJson() const {
  return {{"ncc_stitched", stitched},
          {"ncc_overlay", overlay},
          {"texels", texels},
          {"photos", photos},
          {"kept", keep_stitched ? "stitched" : "overlay"},
          {"reason", reason}};
}

namespace {

struct Sums {
  double stitched = 0, overlay = 0;
  size_t count = 0;
};

constexpr int kTerms = 9;  // the box sums per texel (AddRowTerms)

// Adds (kSign 1) or removes (-1) row y's terms to the window's column sums ([x][q], q: w, w c,
// w c^2, w s, w s^2, w s c, w o, w o^2, w o c, with c, s, o the witness's, stitched and
// overlay luminance and w the validity).
template <int kSign>
void AddRowTerms(const uchar* v, const uchar* c, const uchar* s, const uchar* o, int cols,
                 int32_t* column) {
  for (int x = 0; x < cols; ++x) {
    const int32_t w = v[x] != 0, a = c[x], b = s[x], d = o[x];
    const int32_t wa = w * a, wb = w * b, wd = w * d;
    int32_t* q = column + kTerms * x;
    q[0] += kSign * w, q[1] += kSign * wa, q[2] += kSign * wa * a;
    q[3] += kSign * wb, q[4] += kSign * wb * b, q[5] += kSign * wb * a;
    q[6] += kSign * wd, q[7] += kSign * wd * d, q[8] += kSign * wd * a;
  }
}

// Local ZNCC of the two textures' luminance with the witness's, in window x window boxes
// weighted by `valid` (zero outside the matrices), summed over the texels of rows [y0, y1) that
// are valid, whose window is at least half valid and where the witness's local variance is at
// least min_var. The box sums are running sums down and across the band in integers (exact; at
// most 63^2 * 255^2), so no plane-sized buffer is made and the floats are those of summing each
// box whole.
Sums BandCorrelations(const cv::Mat& valid, const cv::Mat& witness, const cv::Mat& stitched,
                      const cv::Mat& overlay, int y0, int y1, int window, double min_var) {
  const int reach = window / 2, cols = valid.cols;
  const int h0 = std::max(0, y0 - reach), h1 = std::min(valid.rows, y1 + reach);
  const cv::Rect rows(0, h0, cols, h1 - h0);
  cv::Mat lc, ls, lo;
  cv::cvtColor(witness(rows), lc, cv::COLOR_BGR2GRAY);
  cv::cvtColor(stitched(rows), ls, cv::COLOR_BGR2GRAY);
  cv::cvtColor(overlay(rows), lo, cv::COLOR_BGR2GRAY);
  std::vector<int32_t> column(static_cast<size_t>(kTerms) * cols, 0);
  auto row_terms = [&](int y, auto add) {
    add(valid.ptr<uchar>(y), lc.ptr<uchar>(y - h0), ls.ptr<uchar>(y - h0), lo.ptr<uchar>(y - h0),
        cols, column.data());
  };
  for (int y = h0; y < std::min(h1, y0 + reach); ++y) row_terms(y, AddRowTerms<1>);
  const double full = 0.5 * window * window;
  Sums sums;
  for (int y = y0; y < y1; ++y) {
    if (y + reach < h1) row_terms(y + reach, AddRowTerms<1>);
    if (y - reach - 1 >= h0) row_terms(y - reach - 1, AddRowTerms<-1>);
    const uchar* v = valid.ptr<uchar>(y);
    int32_t box[kTerms] = {};
    auto add_column = [&](int x, int sign) {
      for (int q = 0; q < kTerms; ++q) box[q] += sign * column[kTerms * x + q];
    };
    for (int x = 0; x < std::min(reach, cols); ++x) add_column(x, 1);
    for (int x = 0; x < cols; ++x) {
      if (x + reach < cols) add_column(x + reach, 1);
      if (x - reach - 1 >= 0) add_column(x - reach - 1, -1);
      if (!v[x] || box[0] < full) continue;
      const float inv_n = 1.0f / static_cast<float>(box[0]);
      auto mean = [&](int q) { return static_cast<float>(box[q]) * inv_n; };
      const float mc = mean(1), vc = mean(2) - mc * mc;
      if (vc < min_var) continue;
      auto ncc = [&](int q) {
        const float mt = mean(q), vt = mean(q + 1) - mt * mt, cov = mean(q + 2) - mt * mc;
        return cov / std::sqrt(std::max(vt, 1e-6f) * std::max(vc, 1e-6f));
      };
      sums.stitched += ncc(3), sums.overlay += ncc(6), ++sums.count;
    }
  }
  return sums;
}

}  // namespace

StitchGuardResult GuardStitching(const PlaneCandidates& c, int margin, const PlaneTexture& stitched,
                                 const PlaneTexture& overlay, const StitchGuardOptions& o) {
  StitchGuardResult r;
  // A warp that moved nothing (one selected view, registered where it was) leaves the overlay:
  // no photo can tell the two apart.
  if (stitched.image.size() == overlay.image.size() &&
      cv::norm(stitched.image, overlay.image, cv::NORM_INF) == 0 &&
      cv::norm(stitched.observed, overlay.observed, cv::NORM_INF) == 0) {
    r.reason = "the stitched texture is the overlay's, texel for texel";
    return r;
  }
  const cv::Rect inner(margin, margin, stitched.image.cols, stitched.image.rows);
  // Only texels both textures took from the same photo: there the two differ by the stitching's
  // warp alone. Where they took different photos, the witnesses left are the views neither
  // chose (the more oblique ones), and their verdict on which photo is better is biased.
  cv::Mat both = stitched.observed & overlay.observed & stitched.region;
  if (!stitched.source.empty() && !overlay.source.empty())
    both &= stitched.source == overlay.source;
  const double min_var = 2.0 * 2.0;
  // Per witness, in bands of rows with the window's reach above and below (the local sums of a
  // band's rows are those over the whole texture), in parallel; summed in band order.
  constexpr int kBand = 64;
  double sum_s = 0, sum_o = 0;
  for (size_t j = 0; j < c.images.size(); ++j) {
    const ProjectedImage& p = c.images[j];
    // Over the raster rect the candidate sees (its mask is 0 elsewhere, and so are the windows'
    // weights): at part - offset in its matrices, at part - inner.tl() in the textures'.
    const cv::Rect part = p.Roi() & inner;
    if (part.area() < o.window * o.window) continue;
    const cv::Rect in_p = part - p.offset, in_t = part - inner.tl();
    cv::Mat valid = p.mask(in_p) & both(in_t);
    if (!p.occluded.empty()) valid &= ~p.occluded(in_p);
    if (!stitched.source.empty()) valid &= stitched.source(in_t) != static_cast<int>(j);
    if (!overlay.source.empty()) valid &= overlay.source(in_t) != static_cast<int>(j);
    if (cv::countNonZero(valid) < o.window * o.window) continue;
    const cv::Mat candidate = p.image(in_p), ts = stitched.image(in_t), to = overlay.image(in_t);
    std::vector<Sums> bands((valid.rows + kBand - 1) / kBand);
    tbb::parallel_for(0, static_cast<int>(bands.size()), [&](int b) {
      bands[b] = BandCorrelations(valid, candidate, ts, to, b * kBand,
                                  std::min(valid.rows, (b + 1) * kBand), o.window, min_var);
    });
    size_t count = 0;
    for (const Sums& band : bands)
      sum_s += band.stitched, sum_o += band.overlay, count += band.count;
    if (count == 0) continue;
    r.texels += count;
    ++r.photos;
  }
  if (r.texels) r.stitched = sum_s / r.texels, r.overlay = sum_o / r.texels;
  if (r.texels < static_cast<size_t>(o.min_texels)) {
    r.reason = fmt::format(
        "{} texels seen by a photo that did not give them: no evidence that "
        "stitching agrees better",
        r.texels);
    return r;
  }
  r.keep_stitched = r.stitched > r.overlay + o.min_gain;
  r.reason = r.keep_stitched ? "agrees better with the photos that did not give the texels"
                             : "does not agree clearly better than the overlay with the photos "
                               "that did not give the texels";
  return r;
}

PlaneTexture WarpedOverlay(const PlaneTexture& overlay, int margin,
                           const std::vector<size_t>& view_candidates,
                           const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks) {
  PlaneTexture t = overlay;
  t.image = overlay.image.clone();
  t.observed = overlay.observed.clone();
  const cv::Rect inner(margin, margin, overlay.image.cols, overlay.image.rows);
  for (size_t n = 0; n < view_candidates.size() && n < images.size(); ++n) {
    const cv::Mat gave = overlay.source == static_cast<int>(view_candidates[n]);
    images[n](inner).copyTo(t.image, gave & masks[n](inner));
    t.observed.setTo(0, gave & ~masks[n](inner));
  }
  return t;
}

StitchGuardResult GuardWarps(const PlaneCandidates& c, int margin, const PlaneTexture& overlay,
                             const std::vector<size_t>& view_candidates,
                             const std::vector<cv::Mat>& images, const std::vector<cv::Mat>& masks,
                             const StitchGuardOptions& o) {
  StitchGuardOptions relaxed = o;
  relaxed.min_gain = o.min_gain - o.warp_slack;
  StitchGuardResult r = GuardStitching(
      c, margin, WarpedOverlay(overlay, margin, view_candidates, images, masks), overlay, relaxed);
  if (r.texels >= static_cast<size_t>(o.min_texels))
    r.reason = r.keep_stitched ? "the warped views agree nearly as well or better"
                               : "the warped views do not agree nearly as well as the overlay "
                                 "with the photos that did not give the texels";
  return r;
}

}  // namespace twintex
