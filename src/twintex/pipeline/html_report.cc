#include "twintex/pipeline/html_report.h"

#include <fmt/format.h>
#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "twintex/core/error.h"
#include "twintex/io/file_util.h"

namespace twintex {
namespace fs = std::filesystem;
namespace {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Base64(const std::vector<uchar>& bytes) {
  std::string out(4 * ((bytes.size() + 2) / 3) + 1, '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(out.data()), bytes.data(),
                                static_cast<int>(bytes.size()));
  out.resize(std::max(n, 0));
  return out;
}

// The JSON file at `path`; InputError "`what`: ..." when it does not parse.
nlohmann::json ReadJson(const fs::path& path, const char* what) {
  try {
    return nlohmann::json::parse(ReadFileBytes(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, std::string(what) + ": " + e.what());
  }
}

// A JSON value in a table cell: numbers to 4 significant digits.
std::string Cell(const nlohmann::json& v) {
  if (v.is_number_float()) return fmt::format("{:.4g}", v.get<double>());
  if (v.is_string()) return Escape(v.get<std::string>());
  if (v.is_null()) return "";
  return Escape(v.dump());
}

class Page {
 public:
  Page(const fs::path& debug, const HtmlReportOptions& o) : debug_(debug), o_(o) {}

  // The picture debug/NAME as an <img>, reduced and embedded; empty when it is not there.
  std::string Picture(const std::string& name, const std::string& caption) {
    return debug_.empty() ? std::string() : PictureFile(debug_ / name, caption, o_.picture_side);
  }
  std::string PictureFile(const fs::path& file, const std::string& caption, int side) {
    if (!fs::exists(file)) return {};
    cv::Mat image = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (image.empty()) return {};
    const double scale = double(side) / std::max(image.cols, image.rows);
    if (scale < 1) cv::resize(image, image, cv::Size(), scale, scale, cv::INTER_AREA);
    std::vector<uchar> jpeg;
    cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, o_.jpeg_quality});
    ++pictures;
    return fmt::format(
        "<figure><img alt=\"{0}\" src=\"data:image/jpeg;base64,{1}\"><figcaption>{0}"
        "</figcaption></figure>",
        Escape(caption), Base64(jpeg));
  }
  size_t pictures = 0;

 private:
  fs::path debug_;
  HtmlReportOptions o_;
};

// Horizontal bars, one per stage, in seconds.
std::string TimingChart(const nlohmann::json& timings) {
  double total = 0, longest = 0;
  for (const auto& [stage, s] : timings.items())
    if (s.is_number()) total += s.get<double>(), longest = std::max(longest, s.get<double>());
  if (longest <= 0) return {};
  std::string svg =
      fmt::format("<svg class=chart width=620 height={} role=img>", 24 * timings.size() + 8);
  int row = 0;
  for (const auto& [stage, s] : timings.items()) {
    if (!s.is_number()) continue;
    const double w = 400 * s.get<double>() / longest;
    svg += fmt::format(
        "<text x=0 y={0}>{1}</text><rect x=110 y={2} width={3:.1f} height=16></rect>"
        "<text x={4:.1f} y={0}>{5:.2f} s</text>",
        24 * row + 18, Escape(stage), 24 * row + 5, std::max(w, 1.0), 116 + w, s.get<double>());
    ++row;
  }
  return svg + fmt::format("</svg><p>total {:.1f} s</p>", total);
}

// Every fallback and limit of a plane, with its reason.
std::vector<std::string> Fallbacks(const nlohmann::json& p) {
  std::vector<std::string> out;
  if (p.value("candidates", 0) == 0)
    out.push_back("no photo sees it: textured from similar planes");
  if (const std::string t = p.value("texel_limited_by", ""); !t.empty())
    out.push_back(fmt::format("texel coarsened to {:.4g} by {}", p.value("texel_size", 0.0), t));
  if (const int k = p.value("views_per_cell_limit", 0); k > 0)
    out.push_back(
        fmt::format("only the {} best candidates kept per visibility cell: the memory cap of {} MB",
                    k, p.value("memory_cap_mb", 0)));
  if (p.value("stitch_skipped", "") == "memory")
    out.push_back(fmt::format("not stitched: stitching's buffers exceed the memory cap of {} MB",
                              p.value("memory_cap_mb", 0)));
  if (p.contains("stitch")) {
    const nlohmann::json& s = p["stitch"];
    if (s.contains("fallback") && !s["fallback"].is_null())
      out.push_back("stitching fell back: " + Cell(s["fallback"]));
    if (s.contains("guard") && s["guard"].value("kept", "") == "overlay")
      out.push_back("guard kept the overlay: " + s["guard"].value("reason", std::string()));
  }
  if (p.contains("grazing_fill") && p["grazing_fill"].value("filled_fraction", 0.0) > 0)
    out.push_back(
        fmt::format("{:.1f} % photo-textured by the grazing fill (seen at up to "
                    "views.max_grazing_angle_deg, from the best-resolving photo)",
                    100 * p["grazing_fill"].value("filled_fraction", 0.0)));
  if (p.contains("inpaint") && p["inpaint"].value("unobserved_fraction", 0.0) > 0)
    out.push_back(fmt::format("{:.1f} % inpainted ({}): no photo observed it",
                              100 * p["inpaint"].value("unobserved_fraction", 0.0),
                              p["inpaint"].value("backend", std::string("?"))));
  if (p.contains("inpaint") && p["inpaint"].contains("synthesized_from"))
    out.push_back("synthesised from plane " + Cell(p["inpaint"]["synthesized_from"]));
  return out;
}

std::string PlaneSection(const nlohmann::json& p, Page* page) {
  const int id = p.value("id", -1);
  std::string html = fmt::format("<section id=plane-{0}><h2>Plane {0}</h2>", id);
  html += "<table class=facts>";
  for (const char* key : {"area", "faces", "candidates", "coverage_candidates", "coverage_selected",
                          "photo_textured_fraction", "texel_size", "texture_size", "stitched"})
    if (p.contains(key)) html += fmt::format("<tr><th>{}</th><td>{}</td></tr>", key, Cell(p[key]));
  html += "</table>";
  const std::vector<std::string> fallbacks = Fallbacks(p);
  if (!fallbacks.empty()) {
    html += "<ul class=fallbacks>";
    for (const std::string& f : fallbacks) html += "<li>" + Escape(f) + "</li>";
    html += "</ul>";
  }
  if (p.contains("selected") && !p["selected"].empty()) {
    html +=
        "<table class=views><tr><th>order</th><th>view</th><th>Q</th><th>G</th><th>C</th>"
        "<th>coverage after</th></tr>";
    int k = 0;
    for (const auto& s : p["selected"])
      html += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
          "</tr>",
          ++k, Cell(s.value("view", nlohmann::json())), Cell(s.value("Q", nlohmann::json())),
          Cell(s.value("G", nlohmann::json())), Cell(s.value("C", nlohmann::json())),
          Cell(s.value("coverage_after", nlohmann::json())));
    html += "</table>";
  }
  const std::string stem = fmt::format("plane_{:03d}", id);
  std::string pictures = page->Picture(stem + "_candidates.png", "candidates' coverage") +
                         page->Picture(stem + "_selection.png", "selection order (Fig. 7)");
  for (int image = 1; image <= 64; ++image) {
    const std::string s = fmt::format("{}_image_{}", stem, image);
    const std::string lols =
        page->Picture(s + "_lols.png", fmt::format("photo {}: LoL0/1/2", image));
    if (lols.empty()) break;
    pictures +=
        lols + page->Picture(s + "_mesh_before.png", fmt::format("photo {}: mesh before", image)) +
        page->Picture(s + "_mesh_after.png", fmt::format("photo {}: mesh after the warp", image));
  }
  pictures += page->Picture(stem + "_occluders.png", "removed by the occluder check (magenta)") +
              page->Picture(stem + "_seams.png", "seams between photos (yellow)") +
              page->Picture(stem + "_inpainted.png", "inpainted (cyan)") +
              page->Picture(stem + "_texture.png", "final texture");
  if (!pictures.empty()) html += "<div class=pictures>" + pictures + "</div>";
  return html + fmt::format(
                    "<p><a href=\"viewer/index.html?plane={}\">in the viewer</a> · <a "
                    "href=\"#top\">top</a></p></section>",
                    id);
}

// twintex eval's metrics.json and --renders pictures (photo | render | difference), where a
// run left them in `dir`.
std::string HeldOutSection(const fs::path& dir, const HtmlReportOptions& o, Page* page) {
  const fs::path metrics_path = dir / "metrics.json";
  if (!fs::exists(metrics_path)) return {};
  const nlohmann::json metrics = ReadJson(metrics_path, "not a twintex eval result");
  std::string html = "<section id=held-out><h2>Held-out views (twintex eval)</h2>";
  if (metrics.contains("mean"))
    html += fmt::format("<p>mean PSNR {} dB, SSIM {}, textured {}</p>",
                        Cell(metrics["mean"].value("psnr", nlohmann::json())),
                        Cell(metrics["mean"].value("ssim", nlohmann::json())),
                        Cell(metrics["mean"].value("textured_fraction", nlohmann::json())));
  html +=
      "<table><tr><th>view</th><th>PSNR</th><th>SSIM</th><th>textured</th><th>straight "
      "lines found / of</th></tr>";
  std::string pictures;
  for (const auto& v : metrics.value("views", nlohmann::json::array())) {
    const std::string view = v.value("view", std::string());
    const nlohmann::json lines = v.value("lines", nlohmann::json::object());
    html += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td></tr>",
                        Escape(view), Cell(v.value("psnr", nlohmann::json())),
                        Cell(v.value("ssim", nlohmann::json())),
                        Cell(v.value("textured_fraction", nlohmann::json())),
                        Cell(lines.value("lines", nlohmann::json())),
                        Cell(lines.value("truth_lines", nlohmann::json())));
    pictures += page->PictureFile(dir / "renders" / (fs::path(view).stem().string() + ".jpg"),
                                  view + ": photo | render | difference", 3 * o.picture_side);
  }
  html += "</table>";
  if (!pictures.empty()) html += "<div class=pictures>" + pictures + "</div>";
  return html + "</section>";
}

}  // namespace

std::string HtmlReportOptions::Check() const {
  if (picture_side != 0 && (picture_side < 64 || picture_side > 4096))
    return "picture side must be 0 (automatic) or 64..4096";
  if (jpeg_quality < 10 || jpeg_quality > 100) return "JPEG quality must be 10..100";
  return {};
}

HtmlReportSummary WriteHtmlReport(const fs::path& out, const HtmlReportOptions& options) {
  if (const std::string e = options.Check(); !e.empty()) throw InputError(out, e);
  const fs::path json_path = out / "report.json";
  const nlohmann::json report = ReadJson(json_path, "not a JSON report");
  if (!report.is_object() || !report.contains("planes") || !report["planes"].is_array())
    throw InputError(json_path, "not a twintex texture report (no planes)");
  const nlohmann::json& planes = report["planes"];
  HtmlReportOptions o = options;
  if (o.picture_side == 0) {
    // The report stays near 24 MB: an embedded JPEG (quality 80, base64) takes about 0.17 bytes
    // per pixel of its side squared at 384 px and more when smaller (the synthetic block's 1643
    // pictures: 40.7 MB at 384 px, 29.6 MB at 296), so 0.25; at most 640 px, at least 160.
    size_t pictures = 0;
    std::error_code ec;
    if (fs::is_directory(out / "debug", ec))
      for (const auto& e : fs::directory_iterator(out / "debug", ec))
        pictures += e.path().extension() == ".png";
    const double side = std::sqrt(24e6 / (0.25 * std::max<size_t>(pictures, 1)));
    o.picture_side = static_cast<int>(std::clamp(side, 160.0, 640.0));
  }
  Page page(fs::exists(out / "debug") ? out / "debug" : fs::path(), o);

  std::string html =
      "<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>twintex report</title>"
      "<style>body{font:14px sans-serif;margin:2em;max-width:1400px}"
      "table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;"
      "text-align:left}figure{display:inline-block;margin:4px;vertical-align:top}"
      "figure img{max-width:420px;display:block}#held-out figure "
      "img{max-width:1300px}figcaption{font-size:12px;color:#555}"
      ".fallbacks{color:#a40}.chart rect{fill:#4a7ab5}.chart text{font-size:12px}"
      "section{border-top:1px solid #999;margin-top:1.5em}</style></head><body id=top>";
  html += "<h1>twintex report</h1><table>";
  for (const char* key : {"stages", "config_file", "up", "peak_memory_mb", "photo_decodes",
                          "mean_selected_views", "planes_reused_from_work"})
    if (report.contains(key))
      html += fmt::format("<tr><th>{}</th><td>{}</td></tr>", key, Cell(report[key]));
  html += "</table>";
  // The viewer's pages are served beside OUT by `twintex view OUT` (not there for a report
  // opened from disk, so the link says how).
  html +=
      "<p><a href=\"viewer/index.html\">The model in the viewer</a> (served by <code>twintex "
      "view OUT</code>, which opens this report at http://127.0.0.1:8642/report.html)</p>";
  if (report.contains("memory_budget")) {
    html += "<h3>Memory budget (MB)</h3><table>";
    for (const auto& [k, v] : report["memory_budget"].items())
      html += fmt::format("<tr><th>{}</th><td>{}</td></tr>", Escape(k), Cell(v));
    html += "</table>";
  }
  if (report.contains("timings_s")) html += "<h3>Timings</h3>" + TimingChart(report["timings_s"]);
  if (report.contains("settings")) {
    html += "<details><summary>Settings (every option as the run resolved it)</summary><table>";
    for (const auto& [section, keys] : report["settings"].items())
      for (const auto& [key, v] : keys.items())
        html += fmt::format("<tr><th>{}.{}</th><td>{}</td></tr>", Escape(section), Escape(key),
                            Cell(v));
    html += "</table></details>";
  }
  if (o.eval_dir.empty()) o.eval_dir = out / "eval";
  if (fs::exists(o.eval_dir / "metrics.json"))
    html += "<p><a href=\"#held-out\">Held-out views</a></p>";
  html +=
      "<h3>Planes</h3><table><tr><th>plane</th><th>area</th><th>views</th><th>stitched</th>"
      "<th>notes</th></tr>";
  for (const auto& p : planes) {
    const int id = p.value("id", -1);
    html += fmt::format(
        "<tr><td><a href=\"#plane-{0}\">{0}</a></td><td>{1}</td><td>{2}</td><td>{3}</td>"
        "<td>{4}</td></tr>",
        id, Cell(p.value("area", nlohmann::json())),
        p.contains("selected") ? p["selected"].size() : 0,
        Cell(p.value("stitched", nlohmann::json())),
        Escape(fmt::format("{}", fmt::join(Fallbacks(p), "; "))));
  }
  html += "</table>";
  html += HeldOutSection(o.eval_dir, o, &page);
  for (const auto& p : planes) html += PlaneSection(p, &page);
  html += "</body></html>\n";

  const fs::path file = out / "report.html", partial = out / "report.html.partial";
  {
    std::ofstream f(partial, std::ios::binary);
    f << html;
    if (!f.flush()) {
      std::error_code ec;
      fs::remove(partial, ec);
      throw InputError(partial, "cannot write the report");
    }
  }
  fs::rename(partial, file);
  return {planes.size(), page.pictures, html.size()};
}

}  // namespace twintex
