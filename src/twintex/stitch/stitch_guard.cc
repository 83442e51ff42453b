#include "twintex/stitch/stitch_guard.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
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

cv::Mat Luminance(const cv::Mat& bgr) {
  cv::Mat g, f;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  g.convertTo(f, CV_32F);
  return f;
}

// Masked local means over a window x window box: sum(w x) / sum(w).
cv::Mat Box(const cv::Mat& x, int window) {
  cv::Mat out;
  cv::boxFilter(x, out, CV_32F, cv::Size(window, window), cv::Point(-1, -1), false,
                cv::BORDER_CONSTANT);
  return out;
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
  const double min_var = 2.0 * 2.0, full = 0.5 * o.window * o.window;
  // Per witness, in bands of rows with the window's reach above and below (the local sums of a
  // band's rows are those over the whole texture): a dozen float buffers of a band, not of the
  // plane (herz-jesu-P8's front: 11 MB each), in parallel; summed in band order.
  constexpr int kBand = 64;
  const int reach = o.window / 2;
  struct Sums {
    double stitched = 0, overlay = 0;
    size_t count = 0;
  };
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
      const int y0 = b * kBand, y1 = std::min(valid.rows, y0 + kBand);
      const int h0 = std::max(0, y0 - reach), h1 = std::min(valid.rows, y1 + reach);
      const cv::Rect rows(0, h0, valid.cols, h1 - h0);
      cv::Mat w;
      valid(rows).convertTo(w, CV_32F, 1.0 / 255);
      const cv::Mat lc = Luminance(candidate(rows));
      const cv::Mat n = Box(w, o.window);
      const cv::Mat inv_n = 1.0 / cv::max(n, 1e-6);
      auto mean = [&](const cv::Mat& x) { return cv::Mat(Box(w.mul(x), o.window).mul(inv_n)); };
      const cv::Mat mc = mean(lc), vc = mean(lc.mul(lc)) - mc.mul(mc);
      auto ncc = [&](const cv::Mat& lt) {
        const cv::Mat mt = mean(lt);
        const cv::Mat vt = mean(lt.mul(lt)) - mt.mul(mt);
        const cv::Mat cov = mean(lt.mul(lc)) - mt.mul(mc);
        cv::Mat den;
        cv::sqrt(cv::max(vt, 1e-6).mul(cv::max(vc, 1e-6)), den);
        return cv::Mat(cov / den);
      };
      const cv::Mat ns = ncc(Luminance(ts(rows))), no = ncc(Luminance(to(rows)));
      Sums& out = bands[b];
      for (int y = y0 - h0; y < y1 - h0; ++y) {
        const uchar* v = valid.ptr<uchar>(y + h0);
        const float *nn = n.ptr<float>(y), *var = vc.ptr<float>(y);
        const float *a = ns.ptr<float>(y), *d = no.ptr<float>(y);
        for (int x = 0; x < valid.cols; ++x)
          if (v[x] && nn[x] >= full && var[x] >= min_var)
            out.stitched += a[x], out.overlay += d[x], ++out.count;
      }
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
