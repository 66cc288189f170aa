// The HTML report: sections present, numbers right, hostile text escaped, the document and
// its SVGs well-formed, self-contained (no network), responsive and printable. Expected
// numbers are derived by hand from the fixture below (the formats print fixed decimals, so
// comparisons are exact strings; no tolerance is involved).
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/report/report.hpp"
#include "aecal_test/synthetic.hpp"
#include "aecal_test/tracked.hpp"
#include "html_check.hpp"

namespace {

using aecal::CalibrationResult;
using aecal::Dataset;
using aecal::report::renderReportHtml;
using aecal::report::ReportOptions;
using aecal::report::test::checkWellFormed;
using aecal::report::test::count;
using aecal::report::test::sectionOf;

const std::vector<std::string> kSectionIds = {
    "summary",       "calibration",        "observability", "residuals",   "image-positions",
    "pose-coverage", "corner-uncertainty", "tc-profiles",   "convergence", "truth",
    "inputs"};

// X = Rz(90 deg) with t = (3, -2, 120): tool x = -image y, tool y = image x, so a covariance
// that is diagonal in the image frame stays diagonal in the tool frame with x and y swapped.
Eigen::Isometry3d trueX() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(3, -2, 120);
  return X;
}

struct Fixture {
  Dataset data;
  CalibrationResult result;
  ReportOptions options;
};

Fixture makeFixture() {
  Fixture f;
  aecal::test::SyntheticOptions o;
  o.count = 8;
  o.seed = 11;
  f.data = aecal::test::makeSynthetic(o, trueX(), aecal::test::syntheticTrueP());
  f.data.observations[2].p_image = Eigen::Vector3d(30, 0, 20);  // outside the +-19 mm aperture
  f.data.observations[0].tc_profile = {{-0.4, 10}, {-0.2, 30}, {0.0, 38}, {0.2, 31}, {0.4, 9}};
  f.data.observations[3].tc_profile = {{1.0, 12}, {0.0, 5}, {0.5, 20}};  // out of y order
  f.data.observations[4].tags = {"rot_x+30"};

  CalibrationResult& r = f.result;
  r.tool_T_image = trueX();
  r.tool_T_image.translation() += Eigen::Vector3d(0.3, 0.4, 0.0);  // true error: 0.5 mm
  r.P_base = aecal::test::syntheticTrueP() + Eigen::Vector3d(0, 0, 0.2);
  Eigen::Matrix<double, 6, 1> var;
  var << 0.01, 0.04, 0.09, 1e-6, 4e-6, 9e-6;  // rho sigma (0.1, 0.2, 0.3) mm, omega (1,2,3) mrad
  r.covariance_X = var.asDiagonal().toDenseMatrix();
  r.covariance_P = Eigen::Vector3d(0.25, 0.16, 0.09).asDiagonal().toDenseMatrix();
  r.corner_sigma_mm = Eigen::Vector4d(0.11, 0.22, 0.33, 0.44);
  r.residuals_mm = {0.1, 0.2, 0.3, 0.1, 0.2, 0.3, 0.1, 5.0};
  r.rejected = {7};
  r.observability.observable = true;
  r.observability.verdict = "observable";
  r.observability.condition_number = 20;
  r.observability.threshold = 1e-6;
  r.observability.singular_values = {10, 8, 6, 5, 4, 3, 2, 1.5, 1, 0.9, 0.7, 0.5};
  r.summary.solver = "auto";
  r.summary.converged = true;
  r.summary.iterations = 7;
  r.summary.wall_time_s = 0.0123;
  r.summary.termination = "converged";
  aecal::SolverSummary cf;
  cf.solver = "closed-form";
  cf.converged = true;
  cf.cost_history = {2.5};
  aecal::SolverSummary ceres;
  ceres.solver = "ceres";
  ceres.converged = true;
  ceres.iterations = 3;
  ceres.cost_history = {100, 10, 1, 0.1};
  r.stages = {cf, ceres};
  f.options.result_name = "run/result.json";
  f.options.data_name = "run/result.data.csv";
  return f;
}

}  // namespace

TEST_CASE("report: every section is there once, with an id and a heading") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  for (const auto& id : kSectionIds) {
    INFO(id);
    CHECK(count(html, "<section id=\"" + id + "\">") == 1);
    CHECK(count(sectionOf(html, id), "<h2>") == 1);
    CHECK(count(html, "href=\"#" + id + "\"") >= 1);  // the navigation links to it
  }
  CHECK(count(html, "<section") == static_cast<int>(kSectionIds.size()));
}

TEST_CASE("report: the document and its SVGs are well-formed") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const auto check = checkWellFormed(html);
  INFO(check.error);
  REQUIRE(check.ok);
  // One chart each for observability, residuals, image positions, pose coverage and corners;
  // one per TC profile (2); one per stage with >= 2 costs (ceres only).
  CHECK(check.elements.at("svg") == 8);
  CHECK(count(html, "viewBox=\"0 0 ") == 8);
  CHECK(count(html, "xmlns=\"http://www.w3.org/2000/svg\"") == 8);
  CHECK(check.elements.at("section") == 11);
}

TEST_CASE("report: numbers of X, P and their 1-sigma") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view cal = sectionOf(html, "calibration");
  // cov(t) = R Sigma_rho R^T with R = Rz(90): sigma (0.1, 0.2, 0.3) -> (0.2, 0.1, 0.3).
  CHECK(cal.find("(3.300 &#177; 0.200, -1.600 &#177; 0.100, 120.000 &#177; 0.300)") !=
        std::string_view::npos);
  // omega sigma 1, 2, 3 mrad in degrees: 0.0573, 0.1146, 0.1719.
  CHECK(cal.find("(0.0573, 0.1146, 0.1719)") != std::string_view::npos);
  CHECK(cal.find("(420.000 &#177; 0.500, -130.000 &#177; 0.400, 80.200 &#177; 0.300)") !=
        std::string_view::npos);
  CHECK(cal.find("90.0000 about (0.0000, 0.0000, 1.0000)") != std::string_view::npos);
  // Row 1 of X: (cos 90, -sin 90, 0, 3.3); -0.000000 is printed without its sign.
  CHECK(cal.find("<td>0.000000</td><td>-1.000000</td><td>0.000000</td><td>3.300</td>") !=
        std::string_view::npos);
}

TEST_CASE("report: residual bars, rejected marks and inlier statistics") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view res = sectionOf(html, "residuals");
  CHECK(count(res, "class=\"bar\"") == 7);
  CHECK(count(res, "class=\"bar rejected\"") == 1);
  // Inliers 0.1, 0.2, 0.3, 0.1, 0.2, 0.3, 0.1: sum of squares 0.29, RMS sqrt(0.29 / 7) = 0.2035,
  // median 0.2, largest 0.3 (the last one, observation 5).
  CHECK(res.find(">RMS</text>") != std::string_view::npos);  // beside the plot, in two lines
  CHECK(res.find(">0.204</text>") != std::string_view::npos);
  CHECK(res.find("0.204 / 0.200") != std::string_view::npos);
  CHECK(res.find("0.300 (observation 5)") != std::string_view::npos);
  CHECK(res.find("observations 7") != std::string_view::npos);
  CHECK(res.find("observation 7: 5.000 mm (rejected as an outlier)") != std::string_view::npos);
  CHECK(sectionOf(html, "summary").find("0.204<span class=\"u\"> mm") != std::string_view::npos);
}

TEST_CASE("report: an outlier far above the inliers is cut, not setting the residual axis") {
  Fixture f = makeFixture();
  // Median residual 0.2 mm, so bars above 6 x 0.2 = 1.2 mm are cut: the outlier 5.0 mm. The
  // axis covers the largest of the rest, 1.15 x 0.3 = 0.345, rounded up to the tick 0.40 (step
  // 0.1); the outlier's bar ends at the top of the plot with two break strokes, and the note
  // gives its value.
  std::string html = renderReportHtml(f.result, &f.data, f.options);
  std::string_view res = sectionOf(html, "residuals");
  CHECK(res.find(">0.40</text>") != std::string_view::npos);
  CHECK(res.find(">0.50</text>") == std::string_view::npos);
  CHECK(count(res, "class=\"break\"") == 2);
  CHECK(res.find("The axis ends at 0.40 mm") != std::string_view::npos);
  CHECK(res.find("observation 7 (5.000 mm)") != std::string_view::npos);

  // An inlier kept at 3.0 mm is cut too (the rule looks at all residuals, not the rejection):
  // median (0.2 + 0.3) / 2 = 0.25, so above 1.5 mm is cut; the rest reach 0.3.
  f.result.residuals_mm[6] = 3.0;
  html = renderReportHtml(f.result, &f.data, f.options);
  res = sectionOf(html, "residuals");
  CHECK(count(res, "class=\"break\"") == 4);
  CHECK(res.find("observation 6 (3.000 mm), 7 (5.000 mm)") != std::string_view::npos);
  f.result.residuals_mm[6] = 0.1;

  // An outlier of 0.8 mm (< 1.2) sets the axis: ticks to 0.80, nothing cut.
  f.result.residuals_mm[7] = 0.8;
  html = renderReportHtml(f.result, &f.data, f.options);
  res = sectionOf(html, "residuals");
  CHECK(res.find(">0.80</text>") != std::string_view::npos);
  CHECK(count(res, "class=\"break\"") == 0);
  CHECK(res.find("The axis ends at") == std::string_view::npos);
}

TEST_CASE("report: the banner shows the gate's sigmas against their bounds, in colour") {
  Fixture f = makeFixture();
  // Worst corner 0.44 mm of the default bound 0.8: above half of it, so amber, bar 55 % full.
  // Rotation sigma: sqrt(9e-6) rad = 0.1719 deg of 1.5 deg, below half, so green, 11.5 %.
  std::string html = renderReportHtml(f.result, &f.data, f.options);
  std::string_view sum = sectionOf(html, "summary");
  CHECK(sum.find("<div class=\"gauge warn\" id=\"gauge-corner\">") != std::string_view::npos);
  CHECK(sum.find("<b>0.440 mm</b> against the bound 0.8 mm") != std::string_view::npos);
  CHECK(sum.find("style=\"width:55.0%\"") != std::string_view::npos);
  CHECK(sum.find("<div class=\"gauge ok\" id=\"gauge-rotation\">") != std::string_view::npos);
  CHECK(sum.find("<b>0.172 deg</b> against the bound 1.5 deg") != std::string_view::npos);
  CHECK(sum.find("style=\"width:11.5%\"") != std::string_view::npos);
  CHECK(sum.find("class=\"verdict warn\"") != std::string_view::npos);

  f.result.corner_sigma_mm = Eigen::Vector4d(0.11, 0.22, 0.33, 0.9);  // above the bound: red
  html = renderReportHtml(f.result, &f.data, f.options);
  sum = sectionOf(html, "summary");
  CHECK(sum.find("<div class=\"gauge bad\" id=\"gauge-corner\">") != std::string_view::npos);
  CHECK(sum.find("(<code>--max-corner-sigma</code>): above it") != std::string_view::npos);
  CHECK(sum.find("style=\"width:100.0%\"") != std::string_view::npos);
  CHECK(sum.find("class=\"verdict bad\"") != std::string_view::npos);
}

TEST_CASE("report: the observability verdict is not said twice") {
  Fixture f = makeFixture();
  f.result.observability.message = "observable: smallest relative singular value 0.05";
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view ob = sectionOf(html, "observability");
  CHECK(ob.find("The data determine X.</p>") != std::string_view::npos);
  CHECK(ob.find("<p>Smallest relative singular value 0.05</p>") != std::string_view::npos);
  CHECK(ob.find("bservable: observable") == std::string_view::npos);
  CHECK(ob.find("observable: smallest") == std::string_view::npos);
  // Decades 1e0 .. 1e-7 (threshold 1e-6, one below): all labelled, the top one "1e0".
  CHECK(ob.find(">1e0</text>") != std::string_view::npos);
  CHECK(ob.find(">1e-7</text>") != std::string_view::npos);
  CHECK(ob.find("1e-0") == std::string_view::npos);
}

TEST_CASE("report: charts never shrink below their viewBox size") {
  Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  // Full-width charts: viewBox 340 wide, drawn 340 to 1.45 x 340 = 493 px, in a scroll box.
  CHECK(sectionOf(html, "residuals")
            .find("<div class=\"chart-box\"><svg xmlns=\"http://www.w3.org/2000/svg\" "
                  "class=\"chart\" viewBox=\"0 0 340 230\" "
                  "style=\"min-width:340px;max-width:493px\"") != std::string_view::npos);
  CHECK(count(html, "<div class=\"chart-box\"><svg ") == count(html, "<svg "));
  // 17 decades below 1e0 at 296 px: 17.4 px each, so every second one is labelled.
  f.result.observability.threshold = 1e-15;
  const std::string low = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view ob = sectionOf(low, "observability");
  CHECK(ob.find(">1e-16</text>") != std::string_view::npos);
  CHECK(ob.find(">1e-2</text>") != std::string_view::npos);
  CHECK(ob.find(">1e-1</text>") == std::string_view::npos);
  CHECK(ob.find(">1e-15</text>") == std::string_view::npos);
}

TEST_CASE("report: AE positions over the image rectangle, corners A-D marked") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view img = sectionOf(html, "image-positions");
  CHECK(count(img, "<circle") == 7);  // inliers as dots
  CHECK(count(img, "class=\"pt rejected\"") == 1);
  CHECK(count(img, "class=\"corner\"") == 4);
  for (const char* c : {">A</text>", ">B</text>", ">C</text>", ">D</text>"}) {
    CHECK(img.find(c) != std::string_view::npos);
  }
  CHECK(img.find("8 points, 1 outside the image rectangle.") != std::string_view::npos);
  CHECK(img.find("observation 2: x 30.00 mm, z 20.00 mm") != std::string_view::npos);
  CHECK(count(img, "class=\"count\"") == 0);  // no two points coincide
}

TEST_CASE("report: coinciding image positions are drawn once, with their count") {
  Fixture f = makeFixture();
  // Observations 5 and 6 at the image point of 4: one dot with "3" for them, 5 dots in all.
  f.data.observations[5].p_image = f.data.observations[4].p_image;
  f.data.observations[6].p_image = f.data.observations[4].p_image;
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view img = sectionOf(html, "image-positions");
  CHECK(count(img, "<circle") == 5);
  CHECK(count(img, "class=\"count\">3</text>") == 1);
  CHECK(img.find("7 inliers at 5 places") != std::string_view::npos);
  // The dot's tooltip names all three.
  CHECK(img.find("observation 4 [rot_x+30]: x ") != std::string_view::npos);
  CHECK(count(img, "\nobservation 5: x ") == 1);
  CHECK(count(img, "\nobservation 6: x ") == 1);
}

TEST_CASE("report: corner uncertainty and true errors") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view cor = sectionOf(html, "corner-uncertainty");
  CHECK(count(cor, "class=\"bar\"") == 4);
  CHECK(count(cor, "class=\"bar truth\"") == 4);
  CHECK(cor.find(">1-sigma, true error [mm]</text>") != std::string_view::npos);  // y axis title
  // Corner A of the default probe is (-19, 0, 0); X only translated by (0.3, 0.4, 0) relative to
  // the truth, so every corner is off by 0.5 mm.
  CHECK(cor.find("<td>A</td><td>(-19.0, 0.0)</td><td>0.110</td><td>0.500</td>") !=
        std::string_view::npos);
  const std::string_view tr = sectionOf(html, "truth");
  CHECK(tr.find("<td>0.0000</td>") != std::string_view::npos);  // rotation error
  CHECK(tr.find("<td>0.5000</td>") != std::string_view::npos);  // translation error
  CHECK(tr.find("0.500, 0.500, 0.500, 0.500") != std::string_view::npos);
  CHECK(tr.find("(0.000, 0.000, 0.200) (|&#916;P| = 0.200)") != std::string_view::npos);
  // Worst ratio true / predicted: 0.5 / 0.11 = 4.55.
  CHECK(tr.find("<td>4.55</td>") != std::string_view::npos);
}

TEST_CASE("report: TC profiles as small multiples with their peak") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view tc = sectionOf(html, "tc-profiles");
  CHECK(count(tc, "<figure") == 2);
  CHECK(tc.find("#0: peak 38 at 0.00 mm</figcaption>") != std::string_view::npos);
  CHECK(tc.find("#3: peak 20 at 0.50 mm</figcaption>") != std::string_view::npos);
  // Each panel has its axes: TC 0 and the shared maximum 38, the y range searched.
  CHECK(count(tc, ">38</text>") == 2);
  CHECK(count(tc, ">TC</text>") == 2);
  CHECK(tc.find(">-0.4</text>") != std::string_view::npos);
  CHECK(tc.find(">0.4</text>") != std::string_view::npos);
  CHECK(count(tc, "class=\"peak\"") == 2);
  CHECK(count(tc, "class=\"dot\"") == 4 + 2);  // 5 and 3 samples, one peak each
  CHECK(tc.find("shared TC scale 0&#8211;38") != std::string_view::npos);
}

TEST_CASE("report: convergence from the stages' cost histories") {
  Fixture f = makeFixture();
  std::string html = renderReportHtml(f.result, &f.data, f.options);
  std::string_view conv = sectionOf(html, "convergence");
  CHECK(count(conv, "<svg") == 1);
  CHECK(count(conv, "<polyline") == 1);
  // Costs 100 .. 0.1 span three decades: log axis with ticks 1e-1 .. 1e2.
  CHECK(conv.find(">1e-1</text>") != std::string_view::npos);
  CHECK(conv.find(">1e2</text>") != std::string_view::npos);
  CHECK(conv.find(">cost (log scale)</text>") != std::string_view::npos);  // the y axis title
  CHECK(conv.find(">stage 2: ceres</text>") != std::string_view::npos);
  CHECK(count(conv, "<tr><td>") == 2);  // one table row per stage

  for (auto& s : f.result.stages) s.cost_history.clear();
  f.result.summary.initial_cost = 120.5;
  f.result.summary.final_cost = 1.84;
  html = renderReportHtml(f.result, &f.data, f.options);
  conv = sectionOf(html, "convergence");
  CHECK(count(conv, "<svg") == 0);
  CHECK(conv.find("ran 7 iterations from cost 120 to 1.84") != std::string_view::npos);
}

TEST_CASE("report: text from files is escaped (hostile label, provenance, names)") {
  Fixture f = makeFixture();
  f.data.observations[5].tags = {"<script>alert('x')</script>&amp;"};
  f.data.provenance = "\"><img src=x onerror=alert(1)>";
  f.options.provenance = "</section><h2>fake</h2>";
  f.options.result_name = "r<1>.json";
  f.options.details = {{"<b>key</b>", "<i>value</i>"}};
  f.result.summary.message = "<style>body{display:none}</style>";
  f.result.stages[1].solver = "<svg onload=alert(1)>";
  f.result.observability.verdict = "\"quoted\" & <tagged>";
  f.result.input_sha256 = "a.csv:<hex>";
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  CHECK(count(html, "<script") == 0);
  CHECK(count(html, "<img") == 0);
  CHECK(count(html, "<style") == 1);  // only the report's own
  CHECK(count(html, "<svg onload") == 0);
  CHECK(count(html, "<b>key") == 0);
  CHECK(count(html, "<h2>fake") == 0);
  CHECK(html.find("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;&amp;amp;") != std::string::npos);
  CHECK(html.find("&quot;&gt;&lt;img src=x onerror=alert(1)&gt;") != std::string::npos);
  CHECK(html.find("&quot;quoted&quot; &amp; &lt;tagged&gt;") != std::string::npos);
  CHECK(count(html, "<section") == 11);
  const auto check = checkWellFormed(html);
  INFO(check.error);
  CHECK(check.ok);
}

TEST_CASE("escapeHtml: specials, UTF-8 kept, invalid bytes and controls replaced") {
  using aecal::report::escapeHtml;
  CHECK(escapeHtml("a<b>&\"c'") == "a&lt;b&gt;&amp;&quot;c&#39;");
  CHECK(escapeHtml("") == "");
  CHECK(escapeHtml("\xC2\xB5m, 20 \xC2\xB0"
                   "C, \xE2\x89\xA4, \xF0\x9F\x99\x82") ==
        "\xC2\xB5m, 20 \xC2\xB0"
        "C, \xE2\x89\xA4, \xF0\x9F\x99\x82");
  const std::string fffd = "\xEF\xBF\xBD";
  CHECK(escapeHtml("a\xFFz") == "a" + fffd + "z");                     // never valid in UTF-8
  CHECK(escapeHtml("\xC0\xAF") == fffd + fffd);                        // overlong '/'
  CHECK(escapeHtml("\xED\xA0\x80") == fffd + fffd + fffd);             // a UTF-16 surrogate
  CHECK(escapeHtml("\xE2\x89") == fffd + fffd);                        // truncated at the end
  CHECK(escapeHtml("\xF4\x90\x80\x80") == fffd + fffd + fffd + fffd);  // above U+10FFFF
  CHECK(escapeHtml(std::string("a\0b", 3)) == "a" + fffd + "b");
  CHECK(escapeHtml("tab\tnl\ncr\r") == "tab\tnl\ncr" + fffd);
}

TEST_CASE("report: self-contained, responsive and printable") {
  const Fixture f = makeFixture();
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(html.find("<meta charset=\"utf-8\"/>") != std::string::npos);
  CHECK(html.find("name=\"viewport\" content=\"width=device-width, initial-scale=1\"") !=
        std::string::npos);
  CHECK(html.find("@media print") != std::string::npos);
  CHECK(html.find("max-width:60rem") != std::string::npos);
  // Nothing to fetch: the only URL is the SVG namespace (an identifier, never loaded).
  CHECK(count(html, "http") == count(html, "xmlns=\"http://www.w3.org/2000/svg\""));
  for (const char* banned : {"<script", "<link", "<img", "<iframe", "src=", "url(", "@import"}) {
    INFO(banned);
    CHECK(count(html, banned) == 0);
  }
}

TEST_CASE("report: without a data set the per-observation sections say why") {
  Fixture f = makeFixture();
  f.options.no_data_reason = "The result names no data set; pass DATA.";
  f.options.data_name.clear();
  f.options.truth_errors = aecal::TruthErrors{0.25, 0.75, Eigen::Vector4d(1, 2, 3, 4)};
  const std::string html = renderReportHtml(f.result, nullptr, f.options);
  for (const char* id : {"image-positions", "pose-coverage", "tc-profiles"}) {
    INFO(id);
    CHECK(sectionOf(html, id).find("The result names no data set; pass DATA.") !=
          std::string_view::npos);
    CHECK(count(sectionOf(html, id), "<svg") == 0);
  }
  // Residuals come from the result, so they are still drawn; true errors from the extras.
  CHECK(count(sectionOf(html, "residuals"), "class=\"bar\"") == 7);
  const std::string_view tr = sectionOf(html, "truth");
  CHECK(tr.find("<td>0.2500</td>") != std::string_view::npos);
  CHECK(tr.find("<td>0.7500</td>") != std::string_view::npos);
  CHECK(tr.find("As stored in the result file") != std::string_view::npos);
  CHECK(checkWellFormed(html).ok);
}

TEST_CASE("report: unobservable, not converged and empty results still render") {
  CalibrationResult r;  // nothing solved: no residuals, no covariance, identity X
  r.observability.observable = false;
  r.observability.verdict = "translations only";
  r.observability.condition_number = std::numeric_limits<double>::infinity();
  r.summary.solver = "auto";
  r.summary.termination = "unobservable";
  std::string html = renderReportHtml(r, nullptr, ReportOptions{});
  CHECK(html.find("Not usable: the data cannot determine X (translations only)") !=
        std::string::npos);
  CHECK(sectionOf(html, "observability").find("<td>\xE2\x88\x9E</td>") != std::string_view::npos);
  CHECK(sectionOf(html, "residuals").find("The result holds no residuals.") !=
        std::string_view::npos);
  CHECK(sectionOf(html, "corner-uncertainty").find("No covariance of X was computed") !=
        std::string_view::npos);
  CHECK(sectionOf(html, "truth").find("No ground truth") != std::string_view::npos);
  CHECK(checkWellFormed(html).ok);

  r.observability.observable = true;
  r.summary.termination = "max iterations";
  html = renderReportHtml(r, nullptr, ReportOptions{});
  CHECK(html.find("Not usable: the solver did not converge (max iterations)") != std::string::npos);
}

TEST_CASE("report: a data set that does not match the result is refused") {
  Fixture f = makeFixture();
  f.data.observations.pop_back();
  CHECK_THROWS_AS(renderReportHtml(f.result, &f.data, f.options), aecal::InvalidArgument);
  CHECK_THROWS_WITH(renderReportHtml(f.result, &f.data, f.options),
                    Catch::Contains("'run/result.data.csv' has 7 observations but the result "
                                    "has 8 residuals"));
}

TEST_CASE("rotationsAboutImageAxesRad: rotations about the mean image axes") {
  using aecal::report::rotationsAboutImageAxesRad;
  const Eigen::Isometry3d X = trueX();
  // Image orientations R_mean exp(w_i) in symmetric pairs +-w: their chordal mean is R_mean
  // exactly (the sum is R_mean times a symmetric positive definite matrix for angles < 90 deg),
  // so the function must return the w_i. 1e-12 rad: a few ulps of the rotation entries
  // amplified by so3::log, far below the 1e-3 deg the report prints.
  const Eigen::Matrix3d R_mean =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, -0.7, 0.4).normalized()).toRotationMatrix();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::vector<Eigen::Vector3d> w;
  std::vector<aecal::Observation> obs;
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector3d wk(u(rng), u(rng), u(rng));
    for (const Eigen::Vector3d& wi : {wk, Eigen::Vector3d(-wk)}) {
      w.push_back(wi);
      aecal::Observation o;
      const Eigen::Matrix3d R_img = R_mean * aecal::test::axisAngle(wi);
      o.base_T_tool.linear() = R_img * X.linear().transpose();
      obs.push_back(o);
    }
  }
  const auto got = rotationsAboutImageAxesRad(obs, X);
  REQUIRE(got.size() == w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    INFO(i);
    CHECK((got[i] - w[i]).norm() < 1e-12);
  }
  CHECK(rotationsAboutImageAxesRad({}, X).empty());
}

TEST_CASE("report: pose coverage table from rotations about one axis") {
  // Rotations of -20, -10, 0, 10, 20 deg about image x around a fixed orientation: mean is the
  // middle pose, span 40 deg about x and 0 about y and z; sample std sqrt(1000 / 4) = 15.8 deg.
  Fixture f = makeFixture();
  f.data.observations.resize(5);
  f.result.residuals_mm.resize(5);
  f.result.rejected.clear();
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (int k = 0; k < 5; ++k) {
    const double a = (k - 2) * 10.0 * M_PI / 180.0;
    f.data.observations[static_cast<std::size_t>(k)].base_T_tool.linear() =
        R0 * aecal::test::axisAngle(Eigen::Vector3d(a, 0, 0)) *
        f.result.tool_T_image.linear().transpose();
  }
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view pc = sectionOf(html, "pose-coverage");
  CHECK(pc.find("<tr><td>x (lateral)</td><td>-20.0</td><td>20.0</td><td>40.0</td><td>15.8</td>") !=
        std::string_view::npos);
  CHECK(pc.find("<tr><td>y (elevational)</td><td>0.0</td><td>0.0</td><td>0.0</td><td>0.0</td>") !=
        std::string_view::npos);
  // About x the poses are 10 deg (58 px) apart: 5 dots; about y and z all at 0: one dot each,
  // with the count 5.
  CHECK(count(pc, "<circle") == 5 + 1 + 1);
  CHECK(count(pc, "class=\"count\">5</text>") == 2);
}

TEST_CASE("report: a marker-frame result names its frames and needs the tracker's poses") {
  // docs/collect.md "Solving in the marker frame": X = marker_T_image, P in the tracker frame.
  Fixture f = makeFixture();
  const std::string robot(sectionOf(renderReportHtml(f.result, &f.data, f.options), "calibration"));
  CHECK(robot.find("<code>tool_T_image</code>") != std::string::npos);
  CHECK(robot.find("P = AE in the robot base [mm]") != std::string::npos);
  f.result.pose = aecal::PoseSource::Tracker;
  // The data set has no tracker poses: it cannot be the one a marker-frame result came from.
  CHECK_THROWS_AS(renderReportHtml(f.result, &f.data, f.options), aecal::InvalidArgument);
  CHECK_THROWS_WITH(renderReportHtml(f.result, &f.data, f.options),
                    Catch::Contains("solved in the tracked marker's frame") &&
                        Catch::Contains("run/result.data.csv"));
  std::mt19937_64 rng(2);
  aecal::test::addTrackerPoses(f.data, aecal::test::TrackerSetup{}, rng);
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  const auto check = checkWellFormed(html);
  INFO(check.error);
  CHECK(check.ok);
  const std::string marker(sectionOf(html, "calibration"));
  CHECK(marker.find("<code>marker_T_image</code>") != std::string::npos);
  CHECK(marker.find("translation of X (marker frame) [mm]") != std::string::npos);
  CHECK(marker.find("P = AE in the tracker") != std::string::npos);
  CHECK(marker.find("P = AE in the robot base") == std::string::npos);
}

TEST_CASE("report: the inputs say how far the recorded poses are from the robot's reports") {
  Fixture f = makeFixture();
  const char* kKey = "recorded pose vs the robot's report";
  // Without reported poses (a data set from elsewhere, a manual collection): no row.
  const std::string plain = renderReportHtml(f.result, &f.data, f.options);
  const std::string_view in = sectionOf(plain, "inputs");
  CHECK(in.find("robot") == std::string_view::npos);
  // Reports 0.1 mm from the recorded pose, 0.25 mm on observation 5, none on observation 0
  // (a search without a peak fit records the report itself).
  for (std::size_t i = 0; i < f.data.observations.size(); ++i) {
    aecal::Observation& o = f.data.observations[i];
    Eigen::Isometry3d r = o.base_T_tool;
    r.translation() -= Eigen::Vector3d(i == 5 ? 0.25 : i == 0 ? 0.0 : 0.1, 0, 0);
    o.reported_base_T_tool = r;
  }
  const std::string html = renderReportHtml(f.result, &f.data, f.options);
  INFO(std::string(sectionOf(html, "inputs")));
  CHECK(sectionOf(html, "inputs")
            .find(std::string("<th>") + kKey +
                  "</th><td>moved along image "
                  "y onto the fitted TC peak on 7 of 8 observations, by at "
                  "most 0.250 mm (observation 5)</td>") != std::string_view::npos);
  CHECK(checkWellFormed(html).ok);
}
