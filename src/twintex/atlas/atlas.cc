#include "twintex/atlas/atlas.h"

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#define STB_RECT_PACK_IMPLEMENTATION
#include <stb/stb_rect_pack.h>

namespace twintex {

std::string AtlasOptions::Check() const {
  if (max_texture_size < 64 || max_texture_size > 32768)
    return "atlas.max_texture_size must be 64..32768";
  if (padding < 0 || padding > 64) return "atlas.padding must be 0..64";
  return {};
}

PlaneTexture ComposeOverlay(const Plane& plane, const PlaneCandidates& c, const Selection& s,
                            const SelectOptions& o) {
  PlaneTexture t;
  t.plane = plane.id;
  t.raster = c.raster;
  t.region = c.region;
  t.image = cv::Mat(c.region.size(), CV_8UC3, cv::Scalar::all(0));
  t.observed = cv::Mat(c.region.size(), CV_8UC1, cv::Scalar(0));
  t.source = cv::Mat(c.region.size(), CV_16S, cv::Scalar(-1));
  if (o.compose == "order" || s.steps.size() < 2) {
    for (auto it = s.steps.rbegin(); it != s.steps.rend(); ++it) {
      const ProjectedImage& p = c.images[it->candidate];
      p.image.copyTo(t.image, p.mask);
      t.source.setTo(static_cast<int>(it->candidate), p.mask);
      t.observed |= p.mask;
    }
    return t;
  }
  // Per texel, among all candidates (the selected ones first, in selection order, so that they
  // win ties): the finest resolution of those that see it, then the most frontal of those
  // within compose_min_resolution of it. A candidate that would give less than
  // compose_min_share of the plane gives nothing (a seam costs more than such a sliver gains)
  // and its texels go to the next best.
  std::vector<size_t> order;
  for (const SelectionStep& st : s.steps) order.push_back(st.candidate);
  for (size_t j = 0; j < c.images.size(); ++j)
    if (std::find(order.begin(), order.end(), j) == order.end()) order.push_back(j);
  const cv::Size size = c.region.size();
  auto cell_value = [](const cv::Mat& grid, int cell, int x, int y) {
    if (grid.empty()) return 0.0f;
    return grid.at<float>(std::min(y / cell, grid.rows - 1), std::min(x / cell, grid.cols - 1));
  };
  cv::Mat finest(size, CV_32F, cv::Scalar(0));
  for (size_t j : order) {
    const ProjectedImage& p = c.images[j];
    const int cell = std::max(1, p.resolution_cell);
    for (int y = 0; y < size.height; ++y) {
      const uchar* m = p.mask.ptr<uchar>(y);
      float* f = finest.ptr<float>(y);
      for (int x = 0; x < size.width; ++x)
        if (m[x]) f[x] = std::max(f[x], cell_value(p.resolution, cell, x, y));
    }
    t.observed |= p.mask;
  }
  const double min_texels = o.compose_min_share * cv::countNonZero(c.region);
  std::vector<bool> excluded(c.images.size(), false);
  for (int round = 0; round < 4; ++round) {
    cv::Mat best_cos(size, CV_32F, cv::Scalar(-1));
    t.source.setTo(-1);
    for (size_t j : order) {
      if (excluded[j]) continue;
      const ProjectedImage& p = c.images[j];
      const int cell = std::max(1, p.resolution_cell);
      for (int y = 0; y < size.height; ++y) {
        const uchar* m = p.mask.ptr<uchar>(y);
        const float* f = finest.ptr<float>(y);
        float* b = best_cos.ptr<float>(y);
        int16_t* src = t.source.ptr<int16_t>(y);
        for (int x = 0; x < size.width; ++x) {
          if (!m[x] || cell_value(p.resolution, cell, x, y) < o.compose_min_resolution * f[x])
            continue;
          const float cos_angle = cell_value(p.cos_angle, cell, x, y);
          if (cos_angle > b[x]) b[x] = cos_angle, src[x] = static_cast<int16_t>(j);
        }
      }
    }
    // Drop the smallest contributor (one a round, so that the texels it frees can make another
    // one large enough); stop when none is below the share.
    int smallest = -1, smallest_count = 0;
    for (size_t j : order) {
      if (excluded[j]) continue;
      const int n = cv::countNonZero(t.source == static_cast<int>(j));
      if (n > 0 && n < min_texels && (smallest < 0 || n < smallest_count))
        smallest = static_cast<int>(j), smallest_count = n;
    }
    if (smallest < 0) break;
    excluded[smallest] = true;
  }
  // A texel only excluded candidates saw takes the finest of them (it stays photo-textured).
  const cv::Mat orphan = t.observed & (t.source < 0);
  if (cv::countNonZero(orphan) > 0) {
    cv::Mat best(size, CV_32F, cv::Scalar(-1));
    for (size_t j : order) {
      const ProjectedImage& p = c.images[j];
      const int cell = std::max(1, p.resolution_cell);
      for (int y = 0; y < size.height; ++y) {
        const uchar *m = p.mask.ptr<uchar>(y), *lost = orphan.ptr<uchar>(y);
        float* b = best.ptr<float>(y);
        int16_t* src = t.source.ptr<int16_t>(y);
        for (int x = 0; x < size.width; ++x) {
          if (!m[x] || !lost[x]) continue;
          const float r = cell_value(p.resolution, cell, x, y);
          if (r > b[x]) b[x] = r, src[x] = static_cast<int16_t>(j);
        }
      }
    }
  }
  for (size_t j = 0; j < c.images.size(); ++j) {
    const cv::Mat from = t.source == static_cast<int>(j);
    if (cv::countNonZero(from) > 0) c.images[j].image.copyTo(t.image, from);
  }
  return t;
}

namespace {

// Every texel not in `valid` takes the colour of the nearest valid texel.
cv::Mat FillFromNearest(const cv::Mat& image, const cv::Mat& valid) {
  if (cv::countNonZero(valid) == 0) return image.clone();
  cv::Mat dist, labels;
  cv::distanceTransform(valid == 0, dist, labels, cv::DIST_L2, cv::DIST_MASK_5,
                        cv::DIST_LABEL_PIXEL);
  std::vector<cv::Point> where(cv::countNonZero(valid) + 1);
  for (int r = 0; r < valid.rows; ++r)
    for (int c = 0; c < valid.cols; ++c)
      if (valid.at<uchar>(r, c)) where[labels.at<int>(r, c)] = {c, r};
  cv::Mat out = image.clone();
  for (int r = 0; r < valid.rows; ++r)
    for (int c = 0; c < valid.cols; ++c)
      if (!valid.at<uchar>(r, c))
        out.at<cv::Vec3b>(r, c) = image.at<cv::Vec3b>(where[labels.at<int>(r, c)]);
  return out;
}

}  // namespace

TexturedModel PackAtlases(const PolygonMesh& mesh, const std::vector<Plane>& planes,
                          const std::vector<PlaneTexture>& textures, const Eigen::Vector3d& origin,
                          const AtlasOptions& o) {
  const std::string problem = o.Check();
  if (!problem.empty()) throw std::invalid_argument("AtlasOptions: " + problem);
  TexturedModel model;
  model.origin = origin;
  model.mesh = mesh;
  model.mesh.texcoords.clear();
  model.mesh.face_texcoords.assign(mesh.face_vertices.size(), 0);
  model.mesh.face_material.assign(mesh.NumFaces(), -1);
  model.mesh.material_names.clear();
  model.mesh.texcoords.emplace_back(0, 0);  // for untextured faces
  const int pad = o.padding;
  // Rectangles, packed page by page.
  std::vector<stbrp_rect> rects;
  for (size_t i = 0; i < textures.size(); ++i) {
    const int w = textures[i].image.cols + 2 * pad, h = textures[i].image.rows + 2 * pad;
    if (w > o.max_texture_size || h > o.max_texture_size)
      throw std::invalid_argument(fmt::format("plane texture {}x{} exceeds the atlas size", w, h));
    stbrp_rect r{};
    r.id = static_cast<int>(i);
    r.w = w;
    r.h = h;
    rects.push_back(r);
  }
  std::vector<int> page_of(textures.size(), -1);
  std::vector<cv::Point> at(textures.size());
  std::vector<cv::Size> page_size;
  std::vector<stbrp_rect> todo = rects;
  while (!todo.empty()) {
    const int S = o.max_texture_size;
    std::vector<stbrp_node> nodes(S);
    stbrp_context ctx;
    stbrp_init_target(&ctx, S, S, nodes.data(), static_cast<int>(nodes.size()));
    stbrp_pack_rects(&ctx, todo.data(), static_cast<int>(todo.size()));
    std::vector<stbrp_rect> rest;
    cv::Size used(1, 1);
    const int page = static_cast<int>(page_size.size());
    for (const auto& r : todo) {
      if (!r.was_packed) {
        rest.push_back(r);
        continue;
      }
      page_of[r.id] = page;
      at[r.id] = {r.x, r.y};
      used.width = std::max(used.width, r.x + r.w);
      used.height = std::max(used.height, r.y + r.h);
    }
    if (rest.size() == todo.size()) throw std::runtime_error("atlas packing made no progress");
    page_size.push_back(used);
    todo = std::move(rest);
  }
  for (const cv::Size& s : page_size) {
    model.atlases.emplace_back(s, CV_8UC3, cv::Scalar::all(0));
    model.mesh.material_names.push_back(fmt::format("atlas_{}", model.atlases.size() - 1));
  }
  std::vector<int> texture_of_plane(planes.size(), -1);
  for (size_t i = 0; i < textures.size(); ++i)
    texture_of_plane[textures[i].plane] = static_cast<int>(i);
  for (size_t i = 0; i < textures.size(); ++i) {
    const PlaneTexture& t = textures[i];
    cv::Mat padded(t.image.rows + 2 * pad, t.image.cols + 2 * pad, CV_8UC3, cv::Scalar::all(0));
    cv::Mat valid(padded.size(), CV_8UC1, cv::Scalar(0));
    t.image.copyTo(padded(cv::Rect(pad, pad, t.image.cols, t.image.rows)));
    t.observed.copyTo(valid(cv::Rect(pad, pad, t.image.cols, t.image.rows)));
    if (!t.inpainted.empty()) valid(cv::Rect(pad, pad, t.image.cols, t.image.rows)) |= t.inpainted;
    padded = FillFromNearest(padded, valid);
    padded.copyTo(model.atlases[page_of[i]](cv::Rect(at[i], padded.size())));
  }
  // UVs: each textured face's corners through its plane's raster.
  for (const Plane& p : planes) {
    const int ti = texture_of_plane[p.id];
    if (ti < 0) continue;
    const PlaneTexture& t = textures[ti];
    const cv::Size page = page_size[page_of[ti]];
    for (uint32_t f : p.faces) {
      model.mesh.face_material[f] = page_of[ti];
      const size_t begin = mesh.face_offsets[f];
      for (size_t k = 0; k < mesh.FaceSize(f); ++k) {
        const Eigen::Vector3d X = mesh.vertices[mesh.face_vertices[begin + k]];
        // Project onto the plane (faces are only nearly coplanar) and into the raster.
        const Eigen::Vector3d Xp = X - p.normal * (p.normal.dot(X) - p.offset);
        const Eigen::Vector2d tc = t.raster.TexelOf(Xp);
        const double px = at[ti].x + pad + tc.x(), py = at[ti].y + pad + tc.y();
        model.mesh.face_texcoords[begin + k] = static_cast<uint32_t>(model.mesh.texcoords.size());
        model.mesh.texcoords.emplace_back(px / page.width, 1.0 - py / page.height);
      }
    }
  }
  return model;
}

}  // namespace twintex
