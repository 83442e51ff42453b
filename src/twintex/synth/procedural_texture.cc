#include "twintex/synth/procedural_texture.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "twintex/synth/random.h"

namespace twintex::synth {
namespace {

cv::Scalar S(const cv::Vec3f& c) { return cv::Scalar(c[0], c[1], c[2]); }

// Fills rectangle [x0,x1]x[y0,y1] (wall metres, y up) of `img`.
cv::Rect WallRect(const FacadeLayout& l, double texel, double x0, double y0, double x1, double y1) {
  const int rows = static_cast<int>(std::lround(l.height / texel));
  const int c0 = static_cast<int>(std::lround(x0 / texel)),
            c1 = static_cast<int>(std::lround(x1 / texel));
  const int r0 = rows - static_cast<int>(std::lround(y1 / texel));
  const int r1 = rows - static_cast<int>(std::lround(y0 / texel));
  return cv::Rect(c0, r0, std::max(c1 - c0, 1), std::max(r1 - r0, 1));
}

void AddNoise(cv::Mat& img, double scale, double amplitude, uint32_t seed) {
  const cv::Mat n = ValueNoise(img.size(), scale, seed);
  cv::Mat n3;
  cv::merge(std::vector<cv::Mat>{n, n, n}, n3);
  img += n3 * amplitude;
}

}  // namespace

cv::Mat ValueNoise(cv::Size size, double scale, uint32_t seed) {
  cv::RNG rng(seed);
  const int gw = std::max(2, static_cast<int>(size.width / scale) + 2);
  const int gh = std::max(2, static_cast<int>(size.height / scale) + 2);
  cv::Mat grid(gh, gw, CV_32F);
  rng.fill(grid, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::Mat out;
  cv::resize(grid, out, size, 0, 0, cv::INTER_CUBIC);
  return out;
}

FacadeLayout MakeFacadeLayout(double width, double height, int floors, bool door,
                              std::mt19937& rng) {
  FacadeLayout l;
  l.width = width;
  l.height = height;
  l.base_kind = static_cast<int>(rng() % 3);
  const cv::Vec3f plasters[] = {
      {150, 190, 215}, {200, 210, 220}, {120, 160, 190}, {185, 195, 200}, {140, 170, 200}};
  l.plaster = plasters[rng() % 5];
  l.base = l.base_kind == 0   ? cv::Vec3f(60, 75, 150)
           : l.base_kind == 1 ? cv::Vec3f(150, 155, 160)
                              : l.plaster * 0.8f;
  l.base_height = Uniform(rng, 0.6, 1.1);
  const double floor_h = height / floors;
  for (int f = 1; f < floors; ++f) l.cornices.push_back(f * floor_h);
  l.cornices.push_back(height - 0.35);
  // Bays: widths vary a little; pilasters between every few bays.
  const int bays = std::max(1, static_cast<int>(width / Uniform(rng, 2.6, 3.4)));
  const double bay_w = width / bays;
  if (bays >= 4 && rng() % 2)
    for (int b = 0; b <= bays; b += 2)
      l.pilasters.push_back(std::clamp(b * bay_w, 0.25, width - 0.25));
  const double win_w = bay_w * Uniform(rng, 0.38, 0.5);
  const double win_h = floor_h * Uniform(rng, 0.45, 0.58);
  const double sill = floor_h * Uniform(rng, 0.25, 0.32);
  const int door_bay = door ? static_cast<int>(rng() % bays) : -1;
  for (int f = 0; f < floors; ++f)
    for (int b = 0; b < bays; ++b) {
      const double cx = (b + 0.5) * bay_w;
      if (f == 0 && b == door_bay) {
        const double dw = std::min(bay_w * 0.6, 1.6);
        l.openings.push_back({cx - dw / 2, 0.0, cx + dw / 2, std::min(floor_h * 0.8, 2.6),
                              Opening::kDoor, Uniform(rng, 0.15, 0.3)});
        continue;
      }
      // Irregularity: some windows wider, a few bays blind on the ground floor.
      if (f == 0 && rng() % 5 == 0) continue;
      const double w = win_w * (rng() % 6 == 0 ? 1.35 : 1.0);
      const double y0 = f * floor_h + sill + (f == 0 ? 0.2 : 0.0);
      l.openings.push_back({cx - w / 2, y0, cx + w / 2,
                            std::min(y0 + win_h, (f + 1) * floor_h - 0.4), Opening::kWindow,
                            Uniform(rng, 0.05, 0.3)});
    }
  return l;
}

cv::Mat PaintFacade(const FacadeLayout& l, double texel, uint32_t seed) {
  const int cols = std::max(1, static_cast<int>(std::lround(l.width / texel)));
  const int rows = std::max(1, static_cast<int>(std::lround(l.height / texel)));
  cv::Mat img(rows, cols, CV_32FC3, S(l.plaster));
  AddNoise(img, 0.8 / texel, 10, seed);  // stains, large scale
  AddNoise(img, 2.0, 6, seed + 1);       // grain
  // Base: brick, stone blocks, or darker plaster.
  const cv::Rect base =
      WallRect(l, texel, 0, 0, l.width, l.base_height) & cv::Rect(0, 0, cols, rows);
  img(base).setTo(S(l.base));
  if (l.base_kind < 2) {
    const double bh = l.base_kind == 0 ? 0.075 : 0.3, bw = l.base_kind == 0 ? 0.22 : 0.6;
    cv::RNG rng(seed + 2);
    for (int r = 0; r * bh < l.base_height; ++r) {
      const double offset = (r % 2) * bw / 2;
      for (double x = -offset; x < l.width; x += bw) {
        cv::Rect b = WallRect(l, texel, std::max(0.0, x), r * bh, std::min(l.width, x + bw),
                              std::min(l.base_height, (r + 1) * bh)) &
                     base;
        if (b.empty()) continue;
        img(b) += cv::Scalar::all(rng.uniform(-18.0, 18.0));
        // Mortar lines.
        cv::rectangle(img, b, cv::Scalar(170, 180, 185),
                      std::max(1, static_cast<int>(0.012 / texel)));
      }
    }
  }
  // Pilasters and cornices (light trim with a shadow line under/right of it).
  for (double x : l.pilasters) {
    const cv::Rect p =
        WallRect(l, texel, x - 0.2, l.base_height, x + 0.2, l.height) & cv::Rect(0, 0, cols, rows);
    img(p).setTo(S(l.trim * 0.93f));
    const cv::Rect s =
        WallRect(l, texel, x + 0.2, l.base_height, x + 0.25, l.height) & cv::Rect(0, 0, cols, rows);
    img(s) *= 0.8;
  }
  for (double y : l.cornices) {
    const cv::Rect c =
        WallRect(l, texel, 0, y - 0.12, l.width, y + 0.12) & cv::Rect(0, 0, cols, rows);
    img(c).setTo(S(l.trim));
    const cv::Rect s =
        WallRect(l, texel, 0, y - 0.18, l.width, y - 0.12) & cv::Rect(0, 0, cols, rows);
    img(s) *= 0.72;
  }
  // Openings: frame, sill, lintel; the opening itself is dark (the true geometry is recessed).
  for (const Opening& o : l.openings) {
    const double fw = 0.09;
    const cv::Rect frame = WallRect(l, texel, o.x0 - fw, o.y0 - (o.kind == Opening::kDoor ? 0 : fw),
                                    o.x1 + fw, o.y1 + fw) &
                           cv::Rect(0, 0, cols, rows);
    img(frame).setTo(S(l.trim));
    if (o.kind == Opening::kWindow) {
      const cv::Rect sill = WallRect(l, texel, o.x0 - 0.15, o.y0 - 0.2, o.x1 + 0.15, o.y0 - fw) &
                            cv::Rect(0, 0, cols, rows);
      img(sill).setTo(S(l.trim * 0.95f));
      const cv::Rect shadow =
          WallRect(l, texel, o.x0 - 0.15, o.y0 - 0.27, o.x1 + 0.15, o.y0 - 0.2) &
          cv::Rect(0, 0, cols, rows);
      img(shadow) *= 0.7;
      const cv::Rect lintel = WallRect(l, texel, o.x0 - 0.12, o.y1 + fw, o.x1 + 0.12, o.y1 + 0.25) &
                              cv::Rect(0, 0, cols, rows);
      img(lintel).setTo(S(l.trim * 0.9f));
    }
    const cv::Rect hole = WallRect(l, texel, o.x0, o.y0, o.x1, o.y1) & cv::Rect(0, 0, cols, rows);
    img(hole).setTo(cv::Scalar(40, 35, 30));
  }
  cv::Mat out;
  img.convertTo(out, CV_8UC3);
  return out;
}

cv::Mat PaintMaterial(Material m, cv::Size sz, uint32_t seed, cv::Vec3f tint) {
  cv::Mat img(sz, CV_32FC3, cv::Scalar(128, 128, 128));
  const int size = std::min(sz.width, sz.height);
  const double s = size;
  switch (m) {
    case Material::kGlass: {
      for (int r = 0; r < sz.height; ++r) {
        const double t = static_cast<double>(r) / sz.height;
        img.row(r).setTo(cv::Scalar(70 + 40.0 * t, 55 + 30.0 * t, 40 + 20.0 * t));
      }
      AddNoise(img, s / 3, 14, seed);
      const int bar = std::max(1, size / 24);  // mullion cross and frame
      cv::rectangle(img, cv::Rect(0, 0, sz.width, sz.height), cv::Scalar(235, 238, 240), 2 * bar);
      cv::line(img, {sz.width / 2, 0}, {sz.width / 2, sz.height}, cv::Scalar(235, 238, 240), bar);
      cv::line(img, {0, sz.height / 3}, {sz.width, sz.height / 3}, cv::Scalar(235, 238, 240), bar);
      break;
    }
    case Material::kDoor: {
      img.setTo(cv::Scalar(30, 55, 95));
      AddNoise(img, 3, 10, seed);
      const int b = std::max(1, size / 10), w = sz.width, h = sz.height;
      cv::rectangle(img, cv::Rect(b, b, w / 2 - 2 * b, h - 2 * b), cv::Scalar(22, 42, 75),
                    std::max(1, b / 2));
      cv::rectangle(img, cv::Rect(w / 2 + b, b, w / 2 - 2 * b, h - 2 * b), cv::Scalar(22, 42, 75),
                    std::max(1, b / 2));
      break;
    }
    case Material::kReveal:
      img.setTo(cv::Scalar(150, 160, 170));
      AddNoise(img, s / 4, 8, seed);
      break;
    case Material::kSlab:
      img.setTo(cv::Scalar(185, 190, 195));
      AddNoise(img, s / 6, 10, seed);
      break;
    case Material::kFlatRoof:
      img.setTo(cv::Scalar(110, 112, 115));
      AddNoise(img, 2, 25, seed);
      AddNoise(img, s / 3, 15, seed + 1);
      break;
    case Material::kTileRoof: {
      img.setTo(cv::Scalar(40, 60, 150));
      const int row = std::max(2, size / 16);
      for (int r = 0; r < sz.height; r += row) {
        img.row(r).setTo(cv::Scalar(25, 35, 90));
        for (int c = (r / row % 2) * row; c < sz.width; c += 2 * row)
          cv::line(img, {c, r}, {c, std::min(sz.height - 1, r + row)}, cv::Scalar(30, 45, 110), 1);
      }
      AddNoise(img, 4, 12, seed);
      break;
    }
    case Material::kGround: {
      img.setTo(cv::Scalar(92, 95, 98));
      AddNoise(img, 1.5, 22, seed);
      AddNoise(img, s / 5, 12, seed + 1);
      break;
    }
    case Material::kBark:
      img.setTo(cv::Scalar(40, 60, 80));
      AddNoise(img, 2, 20, seed);
      break;
    case Material::kLeaves: {
      img.setTo(cv::Scalar(40, 110, 60));
      AddNoise(img, 2, 45, seed);
      AddNoise(img, 6, 25, seed + 1);
      break;
    }
    case Material::kCarPaint:
      img.setTo(cv::Scalar(tint[0], tint[1], tint[2]));
      AddNoise(img, s / 2, 10, seed);
      break;
    case Material::kCarGlass:
      img.setTo(cv::Scalar(50, 40, 35));
      AddNoise(img, s / 2, 12, seed);
      break;
    case Material::kMetal:
      img.setTo(cv::Scalar(60, 62, 65));
      AddNoise(img, s / 4, 8, seed);
      break;
  }
  cv::Mat out;
  img.convertTo(out, CV_8UC3);
  return out;
}

}  // namespace twintex::synth
