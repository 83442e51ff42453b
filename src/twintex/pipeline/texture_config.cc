#include "twintex/pipeline/texture_config.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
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

template <typename T>
constexpr const char* TypeName() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  if constexpr (std::is_same_v<T, std::string>) return "word";
  if constexpr (std::is_integral_v<T>) return "integer";
  return "number";
}

// A value as YAML that reads back to the same value (numbers: fmt's shortest round trip).
template <typename T>
std::string YamlScalar(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<T, std::string>) {
    const bool plain = !v.empty() && v.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMN"
                                         "OPQRSTUVWXYZ0123456789_./-") == std::string::npos;
    if (plain && v != "true" && v != "false" && v != "null" && v.find_first_of("0123456789") != 0)
      return v;
    std::string quoted = "\"";
    for (char ch : v)
      quoted += ch == '"' || ch == '\\' ? std::string("\\") + ch : std::string(1, ch);
    return quoted + "\"";
  } else {
    return fmt::format("{}", v);
  }
}

// A number's accepted values: an interval, each end open or closed (infinite: unbounded).
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  bool Contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  // "in (0, 90]", ">= 0", "> 0"; empty when unbounded.
  std::string Text() const {
    const bool low = std::isfinite(lo), high = std::isfinite(hi);
    if (low && high)
      return fmt::format("in {}{}, {}{}", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
    if (low) return fmt::format("{} {}", lo_open ? ">" : ">=", lo);
    if (high) return fmt::format("{} {}", hi_open ? "<" : "<=", hi);
    return {};
  }
};
constexpr double kInf = std::numeric_limits<double>::infinity();
Range Closed(double lo, double hi) { return {lo, hi, false, false}; }
Range Open(double lo, double hi) { return {lo, hi, true, true}; }
Range OpenClosed(double lo, double hi) { return {lo, hi, true, false}; }
Range ClosedOpen(double lo, double hi) { return {lo, hi, false, true}; }
Range AtLeast(double lo) { return {lo, kInf, false, false}; }
Range Above(double lo) { return {lo, kInf, true, false}; }

struct Option {
  TextureOptionInfo info;
  // Reads the option's node into the config; InputError naming `path` and the key.
  std::function<void(TextureConfig&, const YAML::Node&, const fs::path&)> read;
  std::function<std::string(TextureConfig&)> yaml;
  std::function<nlohmann::json(TextureConfig&)> json;
};

class OptionTable {
 public:
  // `access` returns the option's field of a config; its type is the option's.
  // A word among `choices`.
  template <typename Access>
  void Add(const char* section, const char* key, Access access, const char* help,
           std::vector<std::string> choices) {
    Add(section, key, access, help, Range{}, std::move(choices));
  }
  // A number in `range` (any value of its type by default).
  template <typename Access>
  void Add(const char* section, const char* key, Access access, const char* help, Range range = {},
           std::vector<std::string> choices = {}) {
    using T = std::remove_reference_t<decltype(access(std::declval<TextureConfig&>()))>;
    Option o;
    o.info = {section, key, TypeName<T>(), help, choices, "", range.Text()};
    TextureConfig defaults;
    const std::string name = fmt::format("{}.{}", section, key);
    if constexpr (std::is_enum_v<T>) {
      // A word parsed once, into the field's enum (`choices` in the enum's order).
      o.info.type = "word";
      o.info.default_value = choices.at(static_cast<size_t>(access(defaults)));
      o.read = [access, name, choices](TextureConfig& c, const YAML::Node& v,
                                       const fs::path& path) {
        if (!v.IsScalar())
          throw InputError(path,
                           fmt::format("{}: expected a single value, found {}", name, Describe(v)));
        const auto it = std::find(choices.begin(), choices.end(), v.Scalar());
        if (it == choices.end())
          throw InputError(path, fmt::format("{}: unknown value '{}' (one of: {})", name,
                                             v.Scalar(), fmt::join(choices, ", ")));
        access(c) = static_cast<T>(it - choices.begin());
      };
      o.yaml = [access, choices](TextureConfig& c) {
        return choices.at(static_cast<size_t>(access(c)));
      };
      o.json = [access, choices](TextureConfig& c) {
        return nlohmann::json(choices.at(static_cast<size_t>(access(c))));
      };
    } else {
      o.info.default_value = YamlScalar(access(defaults));
      o.read = [access, name, choices, range](TextureConfig& c, const YAML::Node& v,
                                              const fs::path& path) {
        if (!v.IsScalar())
          throw InputError(path,
                           fmt::format("{}: expected a single value, found {}", name, Describe(v)));
        T& value = access(c);
        try {
          value = v.as<T>();
        } catch (const YAML::Exception&) {
          const char* kind = std::is_same_v<T, bool>          ? "true or false"
                             : std::is_same_v<T, std::string> ? "a word"
                             : std::is_integral_v<T>          ? "a whole number"
                                                              : "a number";
          throw InputError(path,
                           fmt::format("{}: bad value {} (expected {})", name, Describe(v), kind));
        }
        if constexpr (std::is_floating_point_v<T>)
          if (!std::isfinite(value))
            throw InputError(path, fmt::format("{}: value {} is not finite", name, v.Scalar()));
        if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>)
          if (!range.Contains(static_cast<double>(value)))
            throw InputError(path, fmt::format("{}: {} is out of range (must be {})", name,
                                               v.Scalar(), range.Text()));
        if constexpr (std::is_same_v<T, std::string>)
          if (!choices.empty() && std::find(choices.begin(), choices.end(), value) == choices.end())
            throw InputError(path, fmt::format("{}: unknown value '{}' (one of: {})", name, value,
                                               fmt::join(choices, ", ")));
      };
      o.yaml = [access](TextureConfig& c) { return YamlScalar(access(c)); };
      o.json = [access](TextureConfig& c) { return nlohmann::json(access(c)); };
    }
    options.push_back(std::move(o));
  }
  std::vector<Option> options;
};

// The option table: every key of the configuration file, declared once. The help is one line;
// "ours" marks what the paper does not have.
const std::vector<Option>& Options() {
  static const std::vector<Option> table = [] {
    OptionTable t;
    t.Add(
        "planes", "normal_cos", [](auto& c) -> auto& { return c.planes.normal_cos; },
        "region growing: cos(angle) to join", OpenClosed(0, 1));
    t.Add(
        "planes", "distance_factor", [](auto& c) -> auto& { return c.planes.distance_factor; },
        "max vertex distance to the region's plane, x scene diagonal", AtLeast(0));
    t.Add(
        "planes", "collinear_deg", [](auto& c) -> auto& { return c.planes.collinear_deg; },
        "boundary vertices turning less than this are merged", ClosedOpen(0, 45));
    t.Add(
        "views", "max_view_angle_deg", [](auto& c) -> auto& { return c.views.max_view_angle_deg; },
        "view filter", OpenClosed(0, 90));
    t.Add(
        "views", "max_texel_angle_deg",
        [](auto& c) -> auto& { return c.views.max_texel_angle_deg; },
        "per texel, for view selection and stitching", OpenClosed(0, 90));
    t.Add(
        "views", "max_grazing_angle_deg",
        [](auto& c) -> auto& { return c.views.max_grazing_angle_deg; },
        "ours: texels seen up to this angle that no selected view gave are photo-textured from the "
        "best-resolving view (views/grazing_fill), not inpainted",
        ClosedOpen(0, 90));
    t.Add(
        "views", "max_distance_factor",
        [](auto& c) -> auto& { return c.views.max_distance_factor; }, "view filter, x scene scale",
        Above(0));
    t.Add(
        "views", "max_texel_distance_factor",
        [](auto& c) -> auto& { return c.views.max_texel_distance_factor; },
        "per texel: distance at most this x the scene scale", Above(0));
    t.Add(
        "views", "min_visible_fraction",
        [](auto& c) -> auto& { return c.views.min_visible_fraction; },
        "view filter: a view must see at least this fraction of the plane", ClosedOpen(0, 1));
    t.Add(
        "views", "texel_size", [](auto& c) -> auto& { return c.views.texel_size; },
        "scene units; 0 = median ground sampling distance", AtLeast(0));
    t.Add(
        "views", "max_texture_size", [](auto& c) -> auto& { return c.views.max_texture_size; },
        "texels along the longer side of a plane texture, at most", Closed(16, 32768));
    t.Add(
        "views", "visibility_cell", [](auto& c) -> auto& { return c.views.visibility_cell; },
        "texels per visibility ray, per side, at most", Closed(1, 64));
    t.Add(
        "views", "visibility_min_cells",
        [](auto& c) -> auto& { return c.views.visibility_min_cells; },
        "finer cells (down to one texel) where a plane has fewer than this", AtLeast(0));
    t.Add(
        "views", "max_plane_memory_mb",
        [](auto& c) -> auto& { return c.views.max_plane_memory_mb; },
        "a plane's estimated working set (candidates over what they see, the raster's buffers), at "
        "most the planes' share of --memory; to fit, stitching is left out, then each visibility "
        "cell keeps only its best 16, 8 or 4 candidates, then the texel is coarsened",
        AtLeast(64));
    t.Add(
        "views", "occluders", [](auto& c) -> auto& { return c.occluders.enabled; },
        "per-texel consistency check: unmodelled occluders (docs/view_selection.md)");
    t.Add(
        "views", "occluder_cell", [](auto& c) -> auto& { return c.occluders.cell; },
        "texels per cell", Closed(1, 256));
    t.Add(
        "views", "occluder_threshold", [](auto& c) -> auto& { return c.occluders.threshold; },
        "RGB distance (0-255) from the cell's consensus colour", Above(0));
    t.Add(
        "views", "occluder_min_agreeing", [](auto& c) -> auto& { return c.occluders.min_agreeing; },
        "candidates at the consensus (and more than half of them)", AtLeast(2));
    t.Add(
        "views", "occluder_min_cells", [](auto& c) -> auto& { return c.occluders.min_cells; },
        "narrower disagreements (cells) are misregistration, not occluders", Closed(1, 64));
    t.Add(
        "select", "lambda_gradient", [](auto& c) -> auto& { return c.select.lambda_gradient; },
        "λg (Eq. 1)", AtLeast(0));
    t.Add(
        "select", "lambda_consistency",
        [](auto& c) -> auto& { return c.select.lambda_consistency; }, "λc", AtLeast(0));
    t.Add(
        "select", "lambda_persp", [](auto& c) -> auto& { return c.select.lambda_persp; }, "λp",
        AtLeast(0));
    t.Add(
        "select", "lambda_smooth", [](auto& c) -> auto& { return c.select.lambda_smooth; }, "λs",
        AtLeast(0));
    t.Add(
        "select", "tau", [](auto& c) -> auto& { return c.select.tau; },
        "stop when less than this fraction is unobserved", ClosedOpen(0, 1));
    t.Add(
        "select", "consistency_cell", [](auto& c) -> auto& { return c.select.consistency_cell; },
        "texels per cell of the photo-consistency term C", AtLeast(1));
    t.Add("select", "resolution", [](auto& c) -> auto& { return c.select.resolution; },
          "G: sampling (ours: the view's pixels per metre on the plane) | gradient (the paper's "
          "mean gradient)",
          {"sampling", "gradient"});
    t.Add("select", "compose", [](auto& c) -> auto& { return c.select.compose; },
          "who gives a texel: blend (ours: the cosine-weighted mean of the candidates of nearly "
          "the finest resolution there) | frontal (ours: the most frontal of them) | order (the "
          "paper's overlay, first selected on top)",
          {"frontal", "order", "blend"});
    t.Add(
        "select", "compose_min_resolution",
        [](auto& c) -> auto& { return c.select.compose_min_resolution; },
        "blend, frontal: only views with at least this x the finest pixels per metre at the "
        "texel",
        Closed(0, 1));
    t.Add(
        "select", "blend_feather", [](auto& c) -> auto& { return c.select.blend_feather; },
        "blend: texels over which a view's weight rises from the edge of what it sees",
        Closed(0, 256));
    t.Add(
        "stitch", "enabled", [](auto& c) -> auto& { return c.stitch.enabled; },
        "false: the overlay of §4; with views.occluders: false and select.compose: order, issue "
        "#4's result");
    t.Add(
        "stitch", "margin_fraction", [](auto& c) -> auto& { return c.stitch.margin_fraction; },
        "projections extended by this x B_i's bounding-box diagonal", Closed(0, 0.5));
    t.Add(
        "stitch", "max_icp_rms_fraction",
        [](auto& c) -> auto& { return c.stitch.max_icp_rms_fraction; },
        "fall back to the overlay when ICP's residual > this x icp.max_distance", Above(0));
    t.Add(
        "stitch", "max_rotation_deg", [](auto& c) -> auto& { return c.stitch.max_rotation_deg; },
        "... or when ICP rotates more than this (where ICP registers)", Above(0));
    t.Add("stitch", "registration", [](auto& c) -> auto& { return c.stitch.registration; },
          "edges (ours: B_i against the photo's gradients) | icp (the paper's)", {"edges", "icp"});
    t.Add(
        "stitch", "min_boundary_agreement",
        [](auto& c) -> auto& { return c.stitch.min_boundary_agreement; },
        "ours: stitch a plane only where at least this fraction of its boundary edges lies within "
        "1 px of where the photos show them (pose refinement's verification); 0: every plane",
        Closed(0, 1));
    t.Add(
        "stitch", "guard", [](auto& c) -> auto& { return c.stitch.guard.enabled; },
        "ours: keep the stitched plane only where it agrees better than the overlay with the "
        "photos that did not give its texels (stitch/stitch_guard)");
    t.Add(
        "stitch", "guard_window", [](auto& c) -> auto& { return c.stitch.guard.window; },
        "texels, side of the local correlation window", Closed(3, 63));
    t.Add(
        "stitch", "guard_min_texels", [](auto& c) -> auto& { return c.stitch.guard.min_texels; },
        "fewer compared texels: no evidence, the overlay is kept", AtLeast(0));
    t.Add(
        "stitch", "guard_min_gain", [](auto& c) -> auto& { return c.stitch.guard.min_gain; },
        "stitched kept only when its mean correlation beats the overlay's by this",
        ClosedOpen(0, 1));
    t.Add(
        "stitch", "guard_warp_slack", [](auto& c) -> auto& { return c.stitch.guard.warp_slack; },
        "the warped views are composed only when they beat the overlay by guard_min_gain minus "
        "this",
        Closed(0, 2));
    t.Add(
        "registration", "max_shift", [](auto& c) -> auto& { return c.stitch.edges.max_shift; },
        "px searched each way", Above(0));
    t.Add(
        "registration", "max_rotation_deg",
        [](auto& c) -> auto& { return c.stitch.edges.max_rotation_deg; },
        "searched each way, in 0.25° steps", AtLeast(0));
    t.Add(
        "registration", "shift_prior", [](auto& c) -> auto& { return c.stitch.edges.shift_prior; },
        "score penalty at max_shift (quadratic): of near-equal maxima, the nearer", AtLeast(0));
    t.Add(
        "registration", "min_contrast",
        [](auto& c) -> auto& { return c.stitch.edges.min_contrast; },
        "edges weaker than this x the photo's mean gradient do not register", AtLeast(0));
    t.Add(
        "registration", "single_edge_max_shift",
        [](auto& c) -> auto& { return c.stitch.edges.single_edge_max_shift; },
        "px: one edge alone may not move the photo further (identity then)", AtLeast(0));
    t.Add(
        "registration", "min_samples", [](auto& c) -> auto& { return c.stitch.edges.min_samples; },
        "edge samples per direction; fewer: that direction is not registered", AtLeast(2));
    t.Add(
        "registration", "refine_poses", [](auto& c) -> auto& { return c.poses.enabled; },
        "each photo's pose to the proxy's edges first (ours; docs/stitching.md)");
    t.Add(
        "registration", "pose_tie_points",
        [](auto& c) -> auto& { return c.poses.check_tie_points; },
        "ours: refused where the photo's COLMAP tie points reproject worse with it (median)");
    t.Add(
        "registration", "pose_min_tie_points",
        [](auto& c) -> auto& { return c.poses.min_tie_points; },
        "observations needed for that check (fewer: the edge criteria alone)", AtLeast(1));
    t.Add(
        "registration", "refined_max_shift",
        [](auto& c) -> auto& { return c.stitch.refined_max_shift; },
        "px searched for a photo whose pose was refined; 0: not moved at all", AtLeast(0));
    t.Add(
        "registration", "pose_max_shift", [](auto& c) -> auto& { return c.poses.max_shift; },
        "px of the full photo searched each way", Above(0));
    t.Add(
        "registration", "pose_max_side", [](auto& c) -> auto& { return c.poses.max_side; },
        "px: the photo is decoded at the reduction that brings it to this", AtLeast(64));
    t.Add(
        "registration", "pose_shift_prior", [](auto& c) -> auto& { return c.poses.shift_prior; },
        "as shift_prior, for the photo's search", AtLeast(0));
    t.Add(
        "registration", "pose_min_agreement",
        [](auto& c) -> auto& { return c.poses.min_agreement; },
        "fraction of their length within 1 px of the refined pose, at least", Closed(0, 1));
    t.Add(
        "registration", "pose_min_edges", [](auto& c) -> auto& { return c.poses.min_edges; },
        "edges with a clear gradient peak needed to take a refined pose", AtLeast(1));
    t.Add(
        "registration", "pose_min_agreement_gain",
        [](auto& c) -> auto& { return c.poses.min_agreement_gain; },
        "... and this much more than agreed with the original pose", AtLeast(0));
    t.Add(
        "registration", "pose_sample_step", [](auto& c) -> auto& { return c.poses.sample_step; },
        "px between visibility tests along a projected edge", Above(0));
    t.Add(
        "registration", "pose_passes", [](auto& c) -> auto& { return c.poses.passes; },
        "rotation searches (the second +-3 px around the first)", Closed(1, 4));
    t.Add(
        "registration", "pose_position_iterations",
        [](auto& c) -> auto& { return c.poses.position_iterations; },
        "then rotation and position from each edge's own peak (0: rotation only)", AtLeast(0));
    t.Add(
        "blend", "strip_width", [](auto& c) -> auto& { return c.stitch.blend_strip; },
        "px: Poisson blending within this distance of a seam", AtLeast(0));
    t.Add(
        "illumination", "enabled", [](auto& c) -> auto& { return c.stitch.illumination.enabled; },
        "false: no colour adjustment between the selected views");
    t.Add(
        "illumination", "gain_bias",
        [](auto& c) -> auto& { return c.stitch.illumination.gain_bias; },
        "ours: joint per-image gain/bias on V over all overlaps");
    t.Add(
        "illumination", "histogram",
        [](auto& c) -> auto& { return c.stitch.illumination.histogram; },
        "the paper's histogram specification of V");
    t.Add(
        "illumination", "local", [](auto& c) -> auto& { return c.stitch.illumination.local; },
        "ours: smooth local ratio field in the overlaps");
    t.Add(
        "illumination", "local_sigma",
        [](auto& c) -> auto& { return c.stitch.illumination.local_sigma; }, "px", Above(0));
    t.Add(
        "illumination", "regularisation",
        [](auto& c) -> auto& { return c.stitch.illumination.regularisation; },
        "pull of the gain to 1 and the bias to 0, per sample", AtLeast(0));
    t.Add(
        "inpaint", "enabled", [](auto& c) -> auto& { return c.inpaint_enabled; },
        "false: unobserved texels get the atlas's nearest-colour fill");
    t.Add("inpaint", "backend", [](auto& c) -> auto& { return c.inpaint.backend; },
          "structure | mmrp | telea | shiftmap (mmrp: docs/inpainting.md)",
          {"structure", "mmrp", "telea", "shiftmap"});
    t.Add(
        "inpaint", "patch", [](auto& c) -> auto& { return c.inpaint.structure.patch; },
        "structure: px, odd, the patch compared when choosing shifts", AtLeast(3));
    t.Add(
        "inpaint", "coarse_size", [](auto& c) -> auto& { return c.inpaint.structure.coarse_size; },
        "structure: longer side of the coarsest level, px", AtLeast(32));
    t.Add(
        "inpaint", "telea_radius", [](auto& c) -> auto& { return c.inpaint.telea_radius; },
        "telea: px", Above(0));
    t.Add(
        "inpaint", "mmrp_model", [](auto& c) -> auto& { return c.inpaint.mmrp.model; },
        "TorchScript model (relative: to this file); \"\": $TWINTEX_MMRP_MODEL, else "
        "models/mmrp_facade64.pt");
    t.Add(
        "inpaint", "mmrp_steps", [](auto& c) -> auto& { return c.inpaint.mmrp.steps; },
        "respaced diffusion steps (parameters.md: 250 of 1000)", AtLeast(1));
    t.Add(
        "inpaint", "mmrp_jump_length", [](auto& c) -> auto& { return c.inpaint.mmrp.jump_length; },
        "RePaint's jump length", AtLeast(1));
    t.Add(
        "inpaint", "mmrp_resamplings", [](auto& c) -> auto& { return c.inpaint.mmrp.resamplings; },
        "RePaint's resamplings per jump (1: none)", AtLeast(1));
    t.Add(
        "inpaint", "mmrp_context", [](auto& c) -> auto& { return c.inpaint.mmrp.context; },
        "ours: known context around a hole's box, of its longest side", Closed(0, 4));
    t.Add(
        "inpaint", "mmrp_batch", [](auto& c) -> auto& { return c.inpaint.mmrp.batch; },
        "ours: windows that do not overlap, sampled in one model call a step", Closed(1, 256));
    t.Add(
        "inpaint", "mmrp_seed", [](auto& c) -> auto& { return c.inpaint.mmrp.seed; },
        "the n-th window sampled draws its noise from seed + n");
    t.Add(
        "inpaint", "mmrp_small_variance",
        [](auto& c) -> auto& { return c.inpaint.mmrp.fixed_small_variance; },
        "ours: a fixed-variance model samples with the posterior's variance (false: beta_t)");
    t.Add(
        "inpaint", "mmni", [](auto& c) -> auto& { return c.inpaint.mmrp.mmni; },
        "MMNI; false: plain RePaint");
    t.Add(
        "inpaint", "mmni_parts", [](auto& c) -> auto& { return c.inpaint.mmrp.mmni_parts; },
        "ours: stripes along LoL2's second principal direction", Closed(1, 64));
    t.Add(
        "inpaint", "mmni_mu_max", [](auto& c) -> auto& { return c.inpaint.mmrp.mmni_mu_max; },
        "MMNI mu in [0, 10], 8-bit levels", AtLeast(0));
    t.Add(
        "inpaint", "mmni_sigma_min", [](auto& c) -> auto& { return c.inpaint.mmrp.mmni_sigma_min; },
        "MMNI sigma in [1, 50], 8-bit levels", Above(0));
    t.Add(
        "inpaint", "mmni_sigma_max", [](auto& c) -> auto& { return c.inpaint.mmrp.mmni_sigma_max; },
        "", Above(0));
    t.Add("lines", "detector", [](auto& c) -> auto& { return c.stitch.lines.detector; },
          "elsed | lsd", {"elsed", "lsd"});
    t.Add(
        "lines", "reference_size", [](auto& c) -> auto& { return c.stitch.lines.reference_size; },
        "px thresholds are for a texture this long; smaller ones scale lengths", AtLeast(64));
    t.Add(
        "lines", "merge_cos", [](auto& c) -> auto& { return c.stitch.lines.merge_cos; },
        "LoL0 merging", OpenClosed(0, 1));
    t.Add(
        "lines", "merge_distance", [](auto& c) -> auto& { return c.stitch.lines.merge_distance; },
        "px", AtLeast(0));
    t.Add(
        "lines", "merge_gap", [](auto& c) -> auto& { return c.stitch.lines.merge_gap; }, "px",
        AtLeast(0));
    t.Add(
        "lines", "min_length", [](auto& c) -> auto& { return c.stitch.lines.min_length; },
        "LoL0 keeps global lines at least this long", AtLeast(0));
    t.Add(
        "lines", "match_distance", [](auto& c) -> auto& { return c.stitch.lines.match_distance; },
        "D_l (not scaled), after ICP", AtLeast(0));
    t.Add(
        "lines", "match_distance_registered",
        [](auto& c) -> auto& { return c.stitch.registered_match_distance; },
        "D_l after the edge registration", Above(0));
    t.Add(
        "lines", "match_angle_deg", [](auto& c) -> auto& { return c.stitch.lines.match_angle_deg; },
        "θ", Open(0, 90));
    t.Add(
        "lines", "match_nonoverlap",
        [](auto& c) -> auto& { return c.stitch.lines.match_nonoverlap; }, "N", AtLeast(0));
    t.Add(
        "cluster", "min_length", [](auto& c) -> auto& { return c.stitch.lines.cluster_min_length; },
        "LoL1/LoL2 input lines", AtLeast(0));
    t.Add(
        "cluster", "max_center_distance",
        [](auto& c) -> auto& { return c.stitch.lines.max_center_distance; }, "normalised",
        Above(0));
    t.Add(
        "cluster", "max_radius", [](auto& c) -> auto& { return c.stitch.lines.max_radius; },
        "normalised", Above(0));
    t.Add(
        "icp", "max_distance", [](auto& c) -> auto& { return c.stitch.icp.max_distance; },
        "px, not scaled", Above(0));
    t.Add(
        "icp", "merge_point_distance",
        [](auto& c) -> auto& { return c.stitch.icp.merge_point_distance; }, "px, scaled",
        AtLeast(0));
    t.Add(
        "icp", "trim", [](auto& c) -> auto& { return c.stitch.icp.trim; },
        "best fraction of the pairs used", OpenClosed(0, 1));
    t.Add(
        "icp", "max_iterations", [](auto& c) -> auto& { return c.stitch.icp.max_iterations; },
        "iterations at most", AtLeast(1));
    t.Add(
        "icp", "min_pairs", [](auto& c) -> auto& { return c.stitch.icp.min_pairs; },
        "fewer matched point pairs: no registration", AtLeast(2));
    t.Add(
        "warp", "lambda_align", [](auto& c) -> auto& { return c.stitch.warp.lambda_align; },
        "λa (Eq. 5)", AtLeast(0));
    t.Add(
        "warp", "lambda_preserve", [](auto& c) -> auto& { return c.stitch.warp.lambda_preserve; },
        "λl", AtLeast(0));
    t.Add(
        "warp", "lambda_regular", [](auto& c) -> auto& { return c.stitch.warp.lambda_regular; },
        "λr", AtLeast(0));
    t.Add(
        "warp", "lambda_smooth", [](auto& c) -> auto& { return c.stitch.warp.lambda_smooth; },
        "ours: |ΔV_i - ΔV_j|² over mesh edges", AtLeast(0));
    t.Add(
        "atlas", "max_texture_size", [](auto& c) -> auto& { return c.atlas.max_texture_size; },
        "atlas page size limit", Closed(64, 32768));
    t.Add(
        "atlas", "padding", [](auto& c) -> auto& { return c.atlas.padding; },
        "texels of dilated colour around each plane texture", Closed(0, 64));
    t.Add(
        "tiles", "max_texture_size", [](auto& c) -> auto& { return c.tiles.max_texture_size; },
        "--tiles: a tile's atlas, texels a side (larger buildings are split into cells)",
        Closed(256, 16384));
    t.Add(
        "tiles", "root_texture_size", [](auto& c) -> auto& { return c.tiles.root_texture_size; },
        "--tiles: the root tile's atlas (the whole model, reduced)", Closed(64, 16384));
    return std::move(t.options);
  }();
  return table;
}

// The table's sections, in order of first appearance.
std::vector<std::string> Sections() {
  std::vector<std::string> sections;
  for (const Option& o : Options())
    if (std::find(sections.begin(), sections.end(), o.info.section) == sections.end())
      sections.push_back(o.info.section);
  return sections;
}

// A section's one-line note, where it has one.
const char* SectionHelp(const std::string& section) {
  static const std::map<std::string, const char*> help = {
      {"stitch", "line-guided stitching, §5.2 (docs/stitching.md)"},
      {"registration", "stitch.registration: edges (docs/stitching.md, step 3)"},
      {"illumination", "§5.3, before the seams (docs/optimisation.md)"},
      {"inpaint", "§5.3 (docs/optimisation.md, docs/inpainting.md)"},
      {"lines", "levels of lines, §5.1"},
  };
  const auto it = help.find(section);
  return it == help.end() ? "" : it->second;
}

// `text` with `comment` as a YAML comment from column 29 (at least two spaces after it).
std::string Commented(const std::string& text, const std::string& comment) {
  if (comment.empty()) return text;
  return text + std::string(text.size() + 2 <= 29 ? 29 - text.size() : 2, ' ') + "# " + comment;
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
  // Structure and names before values: a typo is named, not silently ignored.
  const std::vector<std::string> sections = Sections();
  std::map<std::string, std::set<std::string>> known;
  std::vector<std::string> keys;
  for (const Option& o : Options()) {
    known[o.info.section].insert(o.info.key);
    keys.push_back(o.info.section + "." + o.info.key);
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
        throw InputError(path, fmt::format("{}.{}: unknown key{}", section, key,
                                           near.empty() ? "" : " (did you mean " + near + "?)"));
      }
    }
  }
  // Values in the table's order.
  for (const Option& o : Options()) {
    const YAML::Node s = root[o.info.section];
    if (s && s.IsMap() && s[o.info.key]) o.read(c, s[o.info.key], path);
  }
  for (const std::string& p :
       {c.planes.Check(), c.views.Check(), c.occluders.Check(), c.select.Check(), c.stitch.Check(),
        c.poses.Check(), c.atlas.Check(), c.tiles.Check(), c.inpaint.Check()})
    if (!p.empty()) throw InputError(path, p);
  MmrpOptions& mmrp = c.inpaint.mmrp;
  if (!mmrp.model.empty() && fs::path(mmrp.model).is_relative() && !path.empty())
    mmrp.model = (path.parent_path() / mmrp.model).string();  // as written in the file
  // A model that cannot be read ends the run before any work, naming the model file.
  if (const std::string model = c.MmrpModelFile(); !model.empty()) LoadMmrpModel(model);
  return c;
}

std::vector<TextureOptionInfo> TextureOptionTable() {
  std::vector<TextureOptionInfo> infos;
  for (const Option& o : Options()) infos.push_back(o.info);
  return infos;
}

std::string DumpTextureConfig(const TextureConfig& config) {
  TextureConfig c = config;
  std::string out;
  for (const std::string& section : Sections()) {
    out += Commented(section + ":", SectionHelp(section)) + "\n";
    for (const Option& o : Options())
      if (o.info.section == section)
        out += Commented(fmt::format("  {}: {}", o.info.key, o.yaml(c)),
                         o.info.range.empty()  ? o.info.help
                         : o.info.help.empty() ? o.info.range
                                               : fmt::format("{}; {}", o.info.help, o.info.range)) +
               "\n";
  }
  return out;
}

nlohmann::json TextureConfigJson(const TextureConfig& config) {
  TextureConfig c = config;
  nlohmann::json j = nlohmann::json::object();
  for (const Option& o : Options()) j[o.info.section][o.info.key] = o.json(c);
  return j;
}

TextureConfig ReadTextureConfig(const fs::path& path) {
  if (path.empty()) return {};
  return ParseTextureConfig(ReadFileBytes(path, /*allow_empty=*/true), path);
}

}  // namespace twintex
