#include "twintex/pipeline/texture_config.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "twintex/core/error.h"
#include "twintex/io/file_util.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string Nearest(const std::string& wanted, const std::vector<std::string>& known) {
  std::string best;
  size_t best_distance = SIZE_MAX;
  for (const std::string& k : known)
    if (const size_t d = EditDistance(wanted, k); d < best_distance) best_distance = d, best = k;
  return best_distance <= std::max<size_t>(3, wanted.size() / 3) ? best : std::string();
}

std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return "'" + n.Scalar() + "'";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    default:
      return "nothing";
  }
}

}  // namespace

TextureConfig ParseTextureConfig(std::string_view yaml, const fs::path& path) {
  TextureConfig c;
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    throw InputError(path, "cannot read YAML: " + e.msg);
  }
  if (root.IsNull()) return c;
  if (!root.IsMap())
    throw InputError(path, fmt::format("the top level must be a mapping of sections (views:, "
                                       "stitch:, ...), found {}",
                                       Describe(root)));
  // Pass one: the keys this reader knows, in the order below; pass two reads them.
  std::map<std::string, std::set<std::string>> known;
  bool reading = false;
  auto get = [&](const char* section, const char* key, auto* value) {
    if (!reading) {
      known[section].insert(key);
      return;
    }
    const YAML::Node s = root[section];
    if (!s || !s.IsMap() || !s[key]) return;
    const YAML::Node v = s[key];
    using T = std::decay_t<decltype(*value)>;
    const std::string name = fmt::format("{}.{}", section, key);
    if (!v.IsScalar())
      throw InputError(path,
                       fmt::format("{}: expected a single value, found {}", name, Describe(v)));
    try {
      *value = v.as<T>();
    } catch (const YAML::Exception&) {
      const char* kind = std::is_same_v<T, bool>          ? "true or false"
                         : std::is_same_v<T, std::string> ? "a word"
                         : std::is_integral_v<T>          ? "a whole number"
                                                          : "a number";
      throw InputError(path,
                       fmt::format("{}: bad value {} (expected {})", name, Describe(v), kind));
    }
    if constexpr (std::is_floating_point_v<T>)
      if (!std::isfinite(*value))
        throw InputError(path, fmt::format("{}: value {} is not finite", name, v.Scalar()));
  };
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      // Structure and names before values: a typo is named, not silently ignored.
      std::vector<std::string> sections, keys;
      for (const auto& [s, ks] : known) {
        sections.push_back(s);
        for (const std::string& k : ks) keys.push_back(s + "." + k);
      }
      for (const auto& entry : root) {
        if (!entry.first.IsScalar())
          throw InputError(path, "section names must be words, found " + Describe(entry.first));
        const std::string section = entry.first.Scalar();
        if (!known.count(section)) {
          const std::string near = Nearest(section, sections);
          throw InputError(path, fmt::format("{}: unknown section{}", section,
                                             near.empty() ? "" : " (did you mean " + near + "?)"));
        }
        if (entry.second.IsNull()) continue;
        if (!entry.second.IsMap())
          throw InputError(path, fmt::format("{}: expected a mapping of keys, found {}", section,
                                             Describe(entry.second)));
        for (const auto& kv : entry.second) {
          const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : Describe(kv.first);
          if (!known[section].count(key)) {
            const std::string near = Nearest(section + "." + key, keys);
            throw InputError(path,
                             fmt::format("{}.{}: unknown key{}", section, key,
                                         near.empty() ? "" : " (did you mean " + near + "?)"));
          }
        }
      }
      reading = true;
    }
    get("planes", "normal_cos", &c.planes.normal_cos);
    get("planes", "distance_factor", &c.planes.distance_factor);
    get("planes", "collinear_deg", &c.planes.collinear_deg);
    get("views", "max_view_angle_deg", &c.views.max_view_angle_deg);
    get("views", "max_texel_angle_deg", &c.views.max_texel_angle_deg);
    get("views", "max_grazing_angle_deg", &c.views.max_grazing_angle_deg);
    get("views", "max_distance_factor", &c.views.max_distance_factor);
    get("views", "max_texel_distance_factor", &c.views.max_texel_distance_factor);
    get("views", "min_visible_fraction", &c.views.min_visible_fraction);
    get("views", "texel_size", &c.views.texel_size);
    get("views", "max_texture_size", &c.views.max_texture_size);
    get("views", "visibility_cell", &c.views.visibility_cell);
    get("views", "visibility_min_cells", &c.views.visibility_min_cells);
    get("views", "max_plane_memory_mb", &c.views.max_plane_memory_mb);
    get("views", "occluders", &c.occluders.enabled);
    get("views", "occluder_cell", &c.occluders.cell);
    get("views", "occluder_threshold", &c.occluders.threshold);
    get("views", "occluder_min_agreeing", &c.occluders.min_agreeing);
    get("views", "occluder_min_cells", &c.occluders.min_cells);
    get("select", "lambda_gradient", &c.select.lambda_gradient);
    get("select", "lambda_consistency", &c.select.lambda_consistency);
    get("select", "lambda_persp", &c.select.lambda_persp);
    get("select", "lambda_smooth", &c.select.lambda_smooth);
    get("select", "tau", &c.select.tau);
    get("select", "resolution", &c.select.resolution);
    get("select", "compose", &c.select.compose);
    get("select", "compose_min_resolution", &c.select.compose_min_resolution);
    get("stitch", "enabled", &c.stitch.enabled);
    get("stitch", "margin_fraction", &c.stitch.margin_fraction);
    get("stitch", "max_icp_rms_fraction", &c.stitch.max_icp_rms_fraction);
    get("stitch", "max_rotation_deg", &c.stitch.max_rotation_deg);
    get("stitch", "registration", &c.stitch.registration);
    get("stitch", "guard", &c.stitch.guard.enabled);
    get("stitch", "guard_window", &c.stitch.guard.window);
    get("stitch", "guard_min_texels", &c.stitch.guard.min_texels);
    get("stitch", "guard_min_gain", &c.stitch.guard.min_gain);
    get("registration", "max_shift", &c.stitch.edges.max_shift);
    get("registration", "max_rotation_deg", &c.stitch.edges.max_rotation_deg);
    get("registration", "shift_prior", &c.stitch.edges.shift_prior);
    get("registration", "min_contrast", &c.stitch.edges.min_contrast);
    get("registration", "single_edge_max_shift", &c.stitch.edges.single_edge_max_shift);
    get("registration", "refine_poses", &c.poses.enabled);
    get("registration", "pose_tie_points", &c.poses.check_tie_points);
    get("registration", "pose_min_tie_points", &c.poses.min_tie_points);
    get("registration", "refined_max_shift", &c.stitch.refined_max_shift);
    get("registration", "pose_max_shift", &c.poses.max_shift);
    get("registration", "pose_max_side", &c.poses.max_side);
    get("registration", "pose_shift_prior", &c.poses.shift_prior);
    get("registration", "pose_min_agreement", &c.poses.min_agreement);
    get("registration", "pose_min_edges", &c.poses.min_edges);
    get("registration", "pose_min_agreement_gain", &c.poses.min_agreement_gain);
    get("registration", "pose_sample_step", &c.poses.sample_step);
    get("registration", "pose_passes", &c.poses.passes);
    get("registration", "pose_position_iterations", &c.poses.position_iterations);
    get("lines", "match_distance_registered", &c.stitch.registered_match_distance);
    get("blend", "strip_width", &c.stitch.blend_strip);
    get("illumination", "enabled", &c.stitch.illumination.enabled);
    get("illumination", "gain_bias", &c.stitch.illumination.gain_bias);
    get("illumination", "histogram", &c.stitch.illumination.histogram);
    get("illumination", "local", &c.stitch.illumination.local);
    get("illumination", "local_sigma", &c.stitch.illumination.local_sigma);
    get("inpaint", "enabled", &c.inpaint_enabled);
    get("inpaint", "backend", &c.inpaint.backend);
    MmrpOptions& m = c.inpaint.mmrp;
    get("inpaint", "mmrp_model", &m.model);
    get("inpaint", "mmrp_steps", &m.steps);
    get("inpaint", "mmrp_jump_length", &m.jump_length);
    get("inpaint", "mmrp_resamplings", &m.resamplings);
    get("inpaint", "mmrp_context", &m.context);
    get("inpaint", "mmrp_batch", &m.batch);
    get("inpaint", "mmrp_seed", &m.seed);
    get("inpaint", "mmrp_small_variance", &m.fixed_small_variance);
    get("inpaint", "mmni", &m.mmni);
    get("inpaint", "mmni_parts", &m.mmni_parts);
    get("inpaint", "mmni_mu_max", &m.mmni_mu_max);
    get("inpaint", "mmni_sigma_min", &m.mmni_sigma_min);
    get("inpaint", "mmni_sigma_max", &m.mmni_sigma_max);
    LineOptions& l = c.stitch.lines;
    get("lines", "detector", &l.detector);
    get("lines", "reference_size", &l.reference_size);
    get("lines", "merge_cos", &l.merge_cos);
    get("lines", "merge_distance", &l.merge_distance);
    get("lines", "merge_gap", &l.merge_gap);
    get("lines", "min_length", &l.min_length);
    get("lines", "match_distance", &l.match_distance);
    get("lines", "match_angle_deg", &l.match_angle_deg);
    get("lines", "match_nonoverlap", &l.match_nonoverlap);
    get("cluster", "min_length", &l.cluster_min_length);
    get("cluster", "max_center_distance", &l.max_center_distance);
    get("cluster", "max_radius", &l.max_radius);
    get("icp", "max_distance", &c.stitch.icp.max_distance);
    get("icp", "merge_point_distance", &c.stitch.icp.merge_point_distance);
    get("icp", "trim", &c.stitch.icp.trim);
    get("warp", "lambda_align", &c.stitch.warp.lambda_align);
    get("warp", "lambda_preserve", &c.stitch.warp.lambda_preserve);
    get("warp", "lambda_regular", &c.stitch.warp.lambda_regular);
    get("warp", "lambda_smooth", &c.stitch.warp.lambda_smooth);
    get("atlas", "max_texture_size", &c.atlas.max_texture_size);
    get("atlas", "padding", &c.atlas.padding);
  }
  for (const std::string& p :
       {c.planes.Check(), c.views.Check(), c.occluders.Check(), c.select.Check(), c.stitch.Check(),
        c.poses.Check(), c.atlas.Check(), c.inpaint.Check()})
    if (!p.empty()) throw InputError(path, p);
  MmrpOptions& mmrp = c.inpaint.mmrp;
  if (!mmrp.model.empty() && fs::path(mmrp.model).is_relative() && !path.empty())
    mmrp.model = (path.parent_path() / mmrp.model).string();  // as written in the file
  // A model that cannot be read ends the run before any work, naming the model file.
  if (const std::string model = c.MmrpModelFile(); !model.empty()) LoadMmrpModel(model);
  return c;
}

TextureConfig ReadTextureConfig(const fs::path& path) {
  if (path.empty()) return {};
  return ParseTextureConfig(ReadFileBytes(path, /*allow_empty=*/true), path);
}

}  // namespace twintex
