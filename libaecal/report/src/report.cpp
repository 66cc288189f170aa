#include "aecal/report/report.hpp"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "aecal/core/error.hpp"
#include "aecal/core/observability.hpp"
#include "aecal/core/pose_source.hpp"
#include "aecal/core/se3.hpp"
#include "html.hpp"
#include "sections.hpp"

namespace aecal::report {

namespace {

// Inline, no web fonts, no external resources. The page is one column up to 60rem, so it reads
// on a phone and prints on A4. Charts are drawn at 1 to 1.45 CSS px per SVG user unit (html.cpp
// svg()): chart text of 11 units never renders below 11 px; a chart wider than the page, like a
// wide table, scrolls sideways in its box, with a shadow on the side that has more to see.
constexpr const char* kCss = R"css(
:root{--fg:#1d2430;--muted:#5b6575;--line:#d9dee6;--bg:#f6f7f9;--card:#fff;--accent:#2563eb;
--bad:#c62828;--ok:#1b7f3b;--truth:#e08a00}
*{box-sizing:border-box}
html{-webkit-text-size-adjust:100%;text-size-adjust:100%}
body{margin:0;background:var(--bg);color:var(--fg);line-height:1.45;
font:15px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,"Helvetica Neue",Arial,sans-serif}
main{max-width:60rem;margin:0 auto;padding:1rem}
header h1{font-size:1.5rem;margin:.2rem 0}
header p{margin:.2rem 0;color:var(--muted);overflow-wrap:anywhere}
nav{display:flex;flex-wrap:wrap;gap:.3rem .8rem;margin:.6rem 0;font-size:.9rem}
nav a{color:var(--accent);text-decoration:none}
section{background:var(--card);border:1px solid var(--line);border-radius:8px;
padding:.8rem 1rem;margin:1rem 0}
h2{font-size:1.15rem;margin:.1rem 0 .6rem}
p{margin:.4rem 0}
code{font-family:ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;font-size:.88em}
.wrap{overflow-wrap:anywhere}
.verdict{font-weight:600;padding:.5rem .7rem;border-radius:6px}
.verdict.ok{background:#e7f5ec;color:var(--ok)}
.verdict.bad{background:#fdecec;color:var(--bad)}
.verdict.warn{background:#fff4e0;color:#8a4b00}
td.ok{color:var(--ok)}td.bad{color:var(--bad);font-weight:600}
.route{color:var(--muted);font-size:.9rem;overflow-wrap:anywhere}
.cards{display:grid;grid-template-columns:repeat(auto-fit,minmax(9.5rem,1fr));gap:.6rem;
margin:.6rem 0}
.card{border:1px solid var(--line);border-radius:6px;padding:.45rem .6rem}
.card .k{font-size:.78rem;color:var(--muted)}
.card .v{font-size:1.25rem;font-weight:600;overflow-wrap:anywhere}
.card .u{font-size:.8rem;font-weight:400;color:var(--muted)}
.scroll,.chart-box{overflow-x:auto;background:
linear-gradient(to right,var(--card) 30%,rgba(255,255,255,0)) left center/2rem 100% no-repeat local,
linear-gradient(to left,var(--card) 30%,rgba(255,255,255,0)) right center/2rem 100% no-repeat local,
radial-gradient(farthest-side at 0 50%,rgba(0,0,0,.25),rgba(0,0,0,0)) left center/.8rem 100% no-repeat scroll,
radial-gradient(farthest-side at 100% 50%,rgba(0,0,0,.25),rgba(0,0,0,0)) right center/.8rem 100%
no-repeat scroll}
.chart-box{margin:.4rem 0}
.gauges{display:grid;grid-template-columns:repeat(auto-fit,minmax(15rem,1fr));gap:.4rem .9rem;
margin:.5rem 0}
.gauge .gk{font-size:.85rem;color:var(--muted)}
.gauge b{font-weight:700}.gauge code{white-space:nowrap}
.gauge.ok b{color:var(--ok)}.gauge.warn b{color:#8a4b00}.gauge.bad b{color:var(--bad)}
.gbar{position:relative;height:.6rem;background:#e6e9ee;border-radius:3px;margin-top:.15rem}
.gfill{height:100%;border-radius:3px}
.gauge.ok .gfill{background:var(--ok)}.gauge.warn .gfill{background:#d98a00}
.gauge.bad .gfill{background:var(--bad)}
.ghalf{position:absolute;left:50%;top:-.15rem;bottom:-.15rem;border-left:1px dashed var(--fg)}
table{border-collapse:collapse;margin:.5rem 0;font-size:.9rem}
th,td{padding:.25rem .55rem;border-bottom:1px solid var(--line);text-align:left;
vertical-align:top}
thead th{font-weight:600;border-bottom:2px solid var(--line)}
table.kv th{font-weight:500;color:var(--muted);width:40%}
table.kv td{overflow-wrap:anywhere}
table.matrix td{font-family:ui-monospace,Menlo,Consolas,monospace;text-align:right;
border:none;padding:.1rem .6rem}
table.matrix{border-left:2px solid var(--fg);border-right:2px solid var(--fg)}
svg.chart{display:block;width:100%;height:auto}
svg text{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Arial,sans-serif;
fill:var(--fg);font-size:12px}
svg .tick{fill:var(--muted);font-size:11px}
svg .axis{fill:var(--muted);font-size:12px}
svg .label{font-size:12px}
svg .mark{fill:var(--bad);font-size:13px;font-weight:700}
svg .count{fill:#fff;font-size:11px;font-weight:700}
svg .break{stroke:var(--card);stroke-width:2.5}
svg .grid{stroke:var(--line);stroke-width:1}
svg .axis0{stroke:#9aa3b1;stroke-width:1}
svg .ref{stroke:var(--fg);stroke-width:1.2;stroke-dasharray:5 3}
svg .bar{fill:var(--accent)}
svg .bar.rejected{fill:var(--bad)}
svg .bar.truth{fill:var(--truth)}
svg .series{fill:none;stroke:var(--accent);stroke-width:1.6}
svg .dot{fill:var(--accent)}
svg .peak{fill:var(--bad)}
svg .pt{fill:var(--accent);fill-opacity:.7;stroke:#fff;stroke-width:.6}
svg .pt.many{fill-opacity:1}
svg .pt.rejected{fill:var(--bad);stroke:var(--bad);stroke-width:2;fill-opacity:1}
svg path.pt.rejected{fill:none}
svg .image{fill:#eef3fb;stroke:#8aa2c8;stroke-width:1}
svg .face{stroke:var(--fg);stroke-width:4}
svg .corner{fill:var(--fg)}
svg .corner-label{font-weight:700;font-size:13px}
.legend{font-size:.85rem;color:var(--muted)}
.key{display:inline-block;width:.8rem;height:.8rem;margin:0 .3rem 0 .6rem;
vertical-align:-.1rem;border-radius:2px;background:var(--accent)}
.key.rejected{background:var(--bad)}.key.truth{background:var(--truth)}
.key.ref{height:0;border-top:2px dashed var(--fg);border-radius:0;background:none}
.note{font-size:.85rem;color:var(--muted)}
.multiples{display:grid;grid-template-columns:repeat(auto-fill,minmax(10rem,1fr));gap:.5rem}
.multiples.wide{grid-template-columns:repeat(auto-fill,minmax(min(100%,22rem),1fr))}
figure.multiple{margin:0;border:1px solid var(--line);border-radius:4px;padding:.2rem}
figure.multiple figcaption{font-size:.75rem;color:var(--muted);overflow-wrap:anywhere}
figure.multiple .chart-box{margin:0}
footer{color:var(--muted);font-size:.8rem;text-align:center;margin:1rem 0 2rem}
@media (max-width:40rem){body{font-size:14px}main{padding:.5rem}section{padding:.6rem}
table.kv th{width:auto}table.matrix td{padding:.1rem .3rem}}
@media print{body{background:#fff;font-size:11pt}main{max-width:none;padding:0}nav{display:none}
section{border:none;border-top:1px solid #999;border-radius:0;padding:.4rem 0;
break-inside:avoid;page-break-inside:avoid}
.scroll,.chart-box{background:none}a{color:inherit;text-decoration:none}
.verdict.ok,.verdict.warn,.verdict.bad{background:none;border:1px solid currentColor}}
)css";

struct SectionRef {
  const char* id;
  const char* name;
};

constexpr SectionRef kSections[] = {
    {"summary", "Summary"},
    {"calibration", "X and P"},
    {"observability", "Observability"},
    {"residuals", "Residuals"},
    {"image-positions", "Image positions"},
    {"pose-coverage", "Pose coverage"},
    {"corner-uncertainty", "Corner uncertainty"},
    {"tc-profiles", "TC profiles"},
    {"convergence", "Convergence"},
    {"truth", "True errors"},
    {"inputs", "Inputs"},
};

}  // namespace

std::vector<Eigen::Vector3d> rotationsAboutImageAxesRad(
    const std::vector<Observation>& observations, const Eigen::Isometry3d& tool_T_image) {
  std::vector<Eigen::Vector3d> out;
  if (observations.empty()) return out;
  const Eigen::Matrix3d mean = meanImageRotation(observations, tool_T_image.linear());
  out.reserve(observations.size());
  for (const auto& o : observations)
    out.push_back(imageRotationFrom(o, tool_T_image.linear(), mean));
  return out;
}

std::string renderReportHtml(const CalibrationResult& result, const Dataset* data,
                             const ReportOptions& options) {
  // A marker-frame result is judged on the poses it was solved with (docs/collect.md "Solving
  // in the marker frame"): the tracker's, and the marker frame's truth.
  std::optional<Dataset> tracked;
  if (data && result.pose == PoseSource::Tracker) {
    try {
      tracked = withPoses(*data, PoseSource::Tracker);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format(
          "the result was solved in the tracked marker's frame (pose \"tracker\") but the data "
          "set{} cannot be the one it was solved from ({}); pass that data set (or none)",
          options.data_name.empty() ? std::string() : " '" + options.data_name + "'", e.what()));
    }
    data = &*tracked;
  }
  if (data && !result.residuals_mm.empty() &&
      data->observations.size() != result.residuals_mm.size()) {
    throw InvalidArgument(fmt::format(
        "the data set{} has {} observations but the result has {} residuals: it is not the data "
        "set this result was solved from; pass the matching data set (or none)",
        options.data_name.empty() ? std::string() : " '" + options.data_name + "'",
        data->observations.size(), result.residuals_mm.size()));
  }
  const detail::Context c = detail::makeContext(result, data, options);
  std::string html;
  html.reserve(64 * 1024);
  html +=
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"/>\n"
      "<meta name=\"generator\" content=\"aecal report\"/>\n";
  html += "<title>" + escapeHtml(options.title) + "</title>\n<style>" + kCss +
          "</style>\n</head>\n<body>\n<main>\n<header>\n";
  html += "<h1>" + escapeHtml(options.title) + "</h1>\n";
  if (!options.result_name.empty()) {
    html += "<p>Result <code>" + escapeHtml(options.result_name) + "</code>" +
            (options.data_name.empty() || !data
                 ? std::string(", no data set")
                 : ", data set <code>" + escapeHtml(options.data_name) + "</code>") +
            "</p>\n";
  }
  html += "<nav>";
  for (const auto& s : kSections) html += fmt::format("<a href=\"#{}\">{}</a>", s.id, s.name);
  html += "</nav>\n</header>\n";
  html += detail::summarySection(c);
  html += detail::calibrationSection(c);
  html += detail::observabilitySection(c);
  html += detail::residualsSection(c);
  html += detail::imagePositionsSection(c);
  html += detail::poseCoverageSection(c);
  html += detail::cornerSection(c);
  html += detail::tcProfilesSection(c);
  html += detail::convergenceSection(c);
  html += detail::truthSection(c);
  html += detail::inputsSection(c);
  html +=
      "<footer>Generated by <code>aecal report</code>" +
      (options.generated_at.empty() ? std::string() : " on " + escapeHtml(options.generated_at)) +
      ". Lengths in mm, angles in degrees unless stated.</footer>\n";
  html += "</main>\n</body>\n</html>\n";
  return html;
}

}  // namespace aecal::report
