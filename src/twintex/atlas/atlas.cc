#include "twintex/atlas/atlas.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "twintex/views/texel_source.h"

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
  // One selected view: frontal keeps that view (selection decides what is seen); blend
  // blends every candidate that sees a texel well, whatever selection kept.
  const bool blend = o.compose == SelectOptions::Compose::kBlend;
  if (o.compose == SelectOptions::Compose::kOrder || (s.steps.size() < 2 && !blend)) {
    t.source = cv::Mat(c.region.size(), CV_16S, cv::Scalar(-1));
    for (auto it = s.steps.rbegin(); it != s.steps.rend(); ++it) {
      const ProjectedImage& p = c.images[it->candidate];
      p.image.copyTo(t.image(p.Roi()), p.mask);
      t.source(p.Roi()).setTo(static_cast<int>(it->candidate), p.mask);
      t.observed(p.Roi()) |= p.mask;
    }
    return t;
  }
  // Among all candidates, the selected ones first (in selection order) so that they win ties
  // (views/texel_source).
  std::vector<size_t> order;
  for (const SelectionStep& st : s.steps) order.push_back(st.candidate);
  for (size_t j = 0; j < c.images.size(); ++j)
    if (std::find(order.begin(), order.end(), j) == order.end()) order.push_back(j);
  for (const ProjectedImage& p : c.images) t.observed(p.Roi()) |= p.mask;
  t.source = ChooseTexelSources(c, order, o.compose_min_resolution);
  for (size_t j = 0; j < c.images.size(); ++j) {
    const ProjectedImage& p = c.images[j];
    const cv::Mat from = t.source(p.Roi()) == static_cast<int>(j);
    if (cv::countNonZero(from) > 0) p.image.copyTo(t.image(p.Roi()), from);
  }
  if (blend) BlendTexelSources(c, o.compose_min_resolution, o.blend_feather, &t.image);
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
  const size_t bytes = image.elemSize();
  for (int r = 0; r < valid.rows; ++r)
    for (int c = 0; c < valid.cols; ++c)
      if (!valid.at<uchar>(r, c)) {
        const cv::Point from = where[labels.at<int>(r, c)];
        std::memcpy(out.ptr(r, c), image.ptr(from.y, from.x), bytes);
      }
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
  // The selection order behind each texel, for viewers (twintex view's tint): only when a
  // plane knows it.
  const bool ranks = std::any_of(textures.begin(), textures.end(),
                                 [](const PlaneTexture& t) { return !t.selection_rank.empty(); });
  if (ranks)
    for (const cv::Size& s : page_size)
      model.selection_atlases.emplace_back(s, CV_8UC1, cv::Scalar(0));
  std::vector<int> texture_of_plane(planes.size(), -1);
  for (size_t i = 0; i < textures.size(); ++i)
    texture_of_plane[textures[i].plane] = static_cast<int>(i);
  // Each plane into its own rectangle of its page (rectangles never overlap): in parallel.
  tbb::parallel_for(size_t(0), textures.size(), [&](size_t i) {
    const PlaneTexture& t = textures[i];
    cv::Mat padded(t.image.rows + 2 * pad, t.image.cols + 2 * pad, CV_8UC3, cv::Scalar::all(0));
    cv::Mat valid(padded.size(), CV_8UC1, cv::Scalar(0));
    t.image.copyTo(padded(cv::Rect(pad, pad, t.image.cols, t.image.rows)));
    t.observed.copyTo(valid(cv::Rect(pad, pad, t.image.cols, t.image.rows)));
    if (!t.inpainted.empty()) valid(cv::Rect(pad, pad, t.image.cols, t.image.rows)) |= t.inpainted;
    padded = FillFromNearest(padded, valid);
    padded.copyTo(model.atlases[page_of[i]](cv::Rect(at[i], padded.size())));
    if (!t.selection_rank.empty()) {
      cv::Mat rank(padded.size(), CV_8UC1, cv::Scalar(0)),
          in_region(padded.size(), CV_8UC1, cv::Scalar(0));
      const cv::Rect inner(pad, pad, t.image.cols, t.image.rows);
      t.selection_rank.copyTo(rank(inner));
      t.region.copyTo(in_region(inner));
      FillFromNearest(rank, in_region)
          .copyTo(model.selection_atlases[page_of[i]](cv::Rect(at[i], padded.size())));
    }
  });
  // UVs: each textured face's corners through its plane's raster.
  model.face_plane.assign(mesh.NumFaces(), -1);
  for (const Plane& p : planes) {
    for (uint32_t f : p.faces) model.face_plane[f] = p.id;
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
