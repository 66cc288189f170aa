#include "sections.hpp"

#include "section_parts.hpp"

namespace aecal::report::detail {

std::string Context::label(std::size_t i) const {
  std::string s = "observation " + std::to_string(i);
  if (data && i < data->observations.size() && !data->observations[i].tags.empty()) {
    std::string tags;
    for (const auto& t : data->observations[i].tags) tags += (tags.empty() ? "" : ", ") + t;
    s += " [" + tags + "]";
  }
  return s;
}

std::string Context::noDataNote() const {
  return esc(options.no_data_reason.empty()
                 ? "No data set was given, so there is no per-observation data to show."
                 : options.no_data_reason);
}

Context makeContext(const CalibrationResult& result, const Dataset* data,
                    const ReportOptions& options) {
  Context c(result, data, options);
  c.gate = applyGate(result);
  c.rejected.assign(result.residuals_mm.size(), false);
  for (std::size_t i : result.rejected) {
    if (i < c.rejected.size()) c.rejected[i] = true;
  }
  if (data && data->truth) {
    c.truth = compareToTruth(result.tool_T_image, data->truth->tool_T_image, data->probe);
    c.truth_from_data = true;
    c.P_error_mm = result.P_base - data->truth->P_base;
  } else if (options.truth_errors) {
    c.truth = options.truth_errors;
  }
  if (result.corner_sigma_mm) {
    c.corner_sigma_mm = result.corner_sigma_mm;
  } else if (result.covariance_X && data) {
    c.corner_sigma_mm = cornerSigmaMm(result.tool_T_image, *result.covariance_X, data->probe);
  }
  return c;
}

namespace {

/// One bar of the banner: `value` against its gate bound, coloured as the gate colours it
/// (green up to half the bound, amber up to the bound, red above; docs/solvers.md "The quality
/// gate"); the dashed tick marks half the bound.
std::string gauge(std::string_view id, std::string_view name, double value, double bound,
                  std::string_view unit, std::string_view option) {
  const char* cls = !(value <= bound) ? "bad" : value > 0.5 * bound ? "warn" : "ok";
  const double fill = bound > 0 && std::isfinite(value) ? std::clamp(value / bound, 0.0, 1.0) : 1.0;
  return fmt::format(
      "<div class=\"gauge {0}\" id=\"{1}\"><div class=\"gk\">{2} <b>{3} {4}</b> against the "
      "bound {5} {4} (<code>{6}</code>){7}</div><div class=\"gbar\" role=\"img\" "
      "aria-label=\"{2} {3} {4} of {5} {4}\"><div class=\"gfill\" style=\"width:{8}%\"></div>"
      "<div class=\"ghalf\"></div></div></div>\n",
      cls, id, name, num(value, 3), unit, sig(bound), option,
      cls == std::string_view("bad") ? ": above it" : "", num(100 * fill, 1));
}

std::string gateGauges(const GateVerdict& g) {
  if (std::isnan(g.worst_corner_sigma_mm)) return {};
  return "<div class=\"gauges\">\n" +
         gauge("gauge-corner", "worst corner 1-sigma", g.worst_corner_sigma_mm,
               g.criteria.max_corner_sigma_mm, "mm", "--max-corner-sigma") +
         gauge("gauge-rotation", "rotation 1-sigma", g.rotation_sigma_deg,
               g.criteria.max_rotation_sigma_deg, "deg", "--max-rotation-sigma") +
         "</div>\n";
}

}  // namespace

std::string summarySection(const Context& c) {
  const CalibrationResult& r = c.result;
  // The banner is the quality gate's verdict (docs/solvers.md "The quality gate"): green,
  // amber or red, with the deciding number and its bound.
  std::string verdict;
  if (!r.observability.observable) {
    verdict = fmt::format(
        "<p class=\"verdict bad\">Not usable: the data cannot determine X ({}). Add poses "
        "that rotate the probe about at least two image axes and solve again.</p>\n",
        esc(r.observability.verdict.empty() ? "unobservable" : r.observability.verdict));
  } else if (!r.summary.converged) {
    verdict = fmt::format(
        "<p class=\"verdict bad\">Not usable: the solver did not converge ({}). See "
        "<a href=\"#convergence\">convergence</a>.</p>\n",
        esc(r.summary.termination.empty() ? "no reason given" : r.summary.termination));
  } else {
    const char* cls = c.gate.level == GateLevel::Usable     ? "ok"
                      : c.gate.level == GateLevel::Marginal ? "warn"
                                                            : "bad";
    verdict =
        fmt::format("<p class=\"verdict {}\" id=\"gate\">{}</p>\n", cls, esc(c.gate.headline));
    verdict += gateGauges(c.gate);
    if (c.gate.level == GateLevel::NotUsable && c.gate.reasons.size() > 1) {
      verdict += "<ul class=\"gate-reasons\">\n";
      for (const std::string& why : c.gate.reasons) verdict += "<li>" + esc(why) + "</li>\n";
      verdict += "</ul>\n";
    }
    if (c.gate.level == GateLevel::NotUsable) {
      verdict +=
          "<p class=\"note\"><code>aecal export</code> refuses this result without "
          "<code>--force</code>.</p>\n";
    }
  }
  const InlierStats s = inlierStats(c);
  std::string cards;
  auto card = [&cards](std::string_view name, const std::string& value, std::string_view unit,
                       std::string_view id) {
    cards += fmt::format(
        "<div class=\"card\" id=\"{}\"><div class=\"k\">{}</div><div class=\"v\">{}<span "
        "class=\"u\">{}</span></div></div>\n",
        id, name, value, unit);
  };
  card("observations", std::to_string(r.residuals_mm.size()),
       r.rejected.empty() ? "" : fmt::format(" ({} rejected)", r.rejected.size()), "card-n");
  if (s.count > 0) card("residual RMS (inliers)", num(s.rms, 3), " mm", "card-rms");
  if (c.corner_sigma_mm) {
    card("worst corner 1-sigma (predicted)", num(c.corner_sigma_mm->maxCoeff(), 3), " mm",
         "card-corner");
  }
  if (c.truth) {
    card("true error: rotation", num(c.truth->rotation_deg, 3), " deg", "card-true-rot");
    card("true error: translation", num(c.truth->translation_mm, 3), " mm", "card-true-t");
  }
  card("solver", esc(r.summary.solver),
       fmt::format(" {} it., {} ms", r.summary.iterations, num(1e3 * r.summary.wall_time_s, 1)),
       "card-solver");
  return open("summary", "Summary") + verdict + "<div class=\"cards\">\n" + cards + "</div>\n" +
         (r.summary.message.empty()
              ? std::string()
              : fmt::format("<p class=\"route\">{}</p>\n", esc(r.summary.message))) +
         std::string(kClose);
}

std::string calibrationSection(const Context& c) {
  const CalibrationResult& r = c.result;
  const Eigen::Matrix4d M = r.tool_T_image.matrix();
  std::string out = open("calibration", "Calibration: X and P");
  const bool marker = r.pose == PoseSource::Tracker;  // docs/collect.md "Tracked marker"
  out += marker
             ? "<p>Solved with the tracker's poses (<code>--pose tracker</code>): X = "
               "<code>marker_T_image</code> maps a point of the image frame (mm, after scaling) "
               "into the tracked marker's frame (PLUS's ImageToProbe); P is the AE in the "
               "tracker's frame. B<sub>i</sub> = <code>tracker_T_marker</code>, "
               "B<sub>i</sub> X p<sub>i</sub> = P (paper Eq. 3).</p>\n"
             : "<p>X = <code>tool_T_image</code> maps a point of the image frame (mm, after "
               "scaling) into the tooltip frame; P = <code>P_base</code> is the AE in the robot "
               "base. B<sub>i</sub> X p<sub>i</sub> = P (paper Eq. 3).</p>\n";
  const char* p_label =
      marker ? "P = AE in the tracker's frame [mm]" : "P = AE in the robot base [mm]";
  out +=
      "<div class=\"scroll\"><table class=\"matrix\" id=\"X-matrix\" data-must-fit=\"\"><tbody>\n";
  for (int i = 0; i < 4; ++i) {
    out += "<tr>";
    for (int j = 0; j < 4; ++j) out += fmt::format("<td>{}</td>", num(M(i, j), j < 3 ? 6 : 3));
    out += "</tr>\n";
  }
  out += "</tbody></table></div>\n";

  const Eigen::Matrix3d R = r.tool_T_image.linear();
  const Eigen::AngleAxisd aa(R);
  const Eigen::Quaterniond q(R);
  const Eigen::Quaterniond qp = q.w() < 0 ? Eigen::Quaterniond(-q.coeffs()) : q;
  KvTable rows;
  const Eigen::Vector3d t = r.tool_T_image.translation();
  if (r.covariance_X) {
    // X exp(delta^) with delta = (rho, omega): the translation moves by R rho to first order,
    // so cov(t) = R Sigma_rho R^T in the tool frame; omega is a rotation about the image axes.
    const Eigen::Matrix3d cov_t = R * r.covariance_X->topLeftCorner<3, 3>() * R.transpose();
    rows.row(marker ? "translation of X (marker frame) [mm]" : "translation of X (tool frame) [mm]",
             vec3Pm(t, sqrtDiag(cov_t), 3));
    const Eigen::Vector3d sig_w = sqrtDiag(r.covariance_X->bottomRightCorner<3, 3>()) * kRadToDeg;
    rows.row("rotation 1-sigma about image x, y, z [deg]", vec3(sig_w, 4));
  } else {
    rows.row(marker ? "translation of X (marker frame) [mm]" : "translation of X (tool frame) [mm]",
             vec3(t, 3));
    rows.row("uncertainty of X",
             "not computed (the solver gives no covariance; "
             "<code>aecal solve</code> with the default auto solver does)");
  }
  rows.row("rotation of X: angle [deg] about axis",
           fmt::format("{} about {}", num(aa.angle() * kRadToDeg, 4), vec3(aa.axis(), 4)));
  rows.row("quaternion (w, x, y, z)", fmt::format("({}, {}, {}, {})", num(qp.w(), 6),
                                                  num(qp.x(), 6), num(qp.y(), 6), num(qp.z(), 6)));
  if (r.covariance_P) {
    rows.row(p_label, vec3Pm(r.P_base, sqrtDiag(*r.covariance_P), 3));
  } else {
    rows.row(p_label, vec3(r.P_base, 3));
  }
  const bool px = c.data && c.data->unit == PointUnit::Pixel;
  rows.row(px ? "pixel spacing lateral, axial [mm/px]" : "scale lateral, axial",
           fmt::format("{}, {} ({})", num(r.scale.x(), 6), num(r.scale.y(), 6),
                       r.scale_estimated ? "estimated" : "fixed"));
  out += rows.html();
  out +=
      "<p class=\"note\">&#177; values are 1-sigma from the covariance of the solve "
      "(right perturbation X exp(&#948;), &#948; = (&#961; [mm], &#969; [rad]) in the image "
      "frame).</p>\n";
  return out + std::string(kClose);
}

std::string observabilitySection(const Context& c) {
  const Observability& ob = c.result.observability;
  std::string out = open("observability", "Observability");
  // "Observable: observable" said one word twice: name the verdict only when it adds to it.
  if (ob.observable) {
    out += "<p class=\"verdict ok\">The data determine X" +
           (ob.verdict.empty() || ob.verdict == "observable" ? std::string()
                                                             : " (" + esc(ob.verdict) + ")") +
           ".</p>\n";
  } else {
    out += fmt::format("<p class=\"verdict bad\">Not observable: {}</p>\n",
                       esc(ob.verdict.empty() ? "no verdict recorded" : ob.verdict));
  }
  if (!ob.message.empty()) {
    // The message starts with the verdict ("observable: smallest ..."), which the banner above
    // already says in words: drop it there too.
    std::string msg = ob.message;
    const std::string prefix = ob.verdict + ": ";
    if (!ob.verdict.empty() && msg.rfind(prefix, 0) == 0 && msg.size() > prefix.size()) {
      msg.erase(0, prefix.size());
      if (msg[0] >= 'a' && msg[0] <= 'z') msg[0] = static_cast<char>(msg[0] - 'a' + 'A');
    }
    out += fmt::format("<p>{}</p>\n", esc(msg));
  }
  KvTable numbers;
  numbers.row("condition number", sig(ob.condition_number));
  numbers.row("threshold on &#963;<sub>min</sub>/&#963;<sub>max</sub>", sig(ob.threshold));
  out += numbers.html();
  const auto& sv = ob.singular_values;
  if (sv.empty()) return out + std::string(kClose);
  // Horizontal bars on a log axis: how far each singular value is below the largest one.
  const double top = *std::max_element(sv.begin(), sv.end());
  if (!(top > 0) || !std::isfinite(top)) return out + std::string(kClose);
  const double floor_exp = -16;
  double lo_exp = 0;
  for (double v : sv) {
    if (v > 0) lo_exp = std::min(lo_exp, std::floor(std::log10(v / top)));
  }
  if (ob.threshold > 0) lo_exp = std::min(lo_exp, std::floor(std::log10(ob.threshold)));
  lo_exp = std::max(lo_exp - 1, floor_exp);
  // Rows 16 apart hold 11 px labels; the top margin holds the "threshold" label, the right
  // one half of the "1e0" tick label.
  const double row = 16, L = 30, R = 14, T = 22, B = 32;
  const double H = T + B + row * toDouble(sv.size());
  const Scale x{lo_exp, 0, L, kChartWidth - R};
  std::string body;
  // A grid line per decade, a label every `every` decades counted from 1e0 so labels ("1e-10"
  // is ~28 px wide) stay >= 34 px apart.
  const double decade_px = (kChartWidth - L - R) / std::max(1.0, -lo_exp);
  const int every = std::max(1, static_cast<int>(std::ceil(34.0 / decade_px)));
  for (int k = 0; k <= static_cast<int>(-lo_exp); ++k) {
    const double e = k == 0 ? 0.0 : -static_cast<double>(k);  // "1e0", not "1e-0"
    body += line(x(e), T, x(e), H - B, "grid");
    if (k % every == 0) {
      body += text(x(e), H - B + 14, "1e" + fmt::format("{:g}", e), "middle", "tick");
    }
  }
  for (std::size_t i = 0; i < sv.size(); ++i) {
    const double rel = sv[i] > 0 ? std::max(std::log10(sv[i] / top), lo_exp) : lo_exp;
    const double y0 = T + row * toDouble(i);
    const bool low = ob.threshold > 0 && sv[i] / top < ob.threshold;
    body += fmt::format(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" class=\"bar{}\">{}"
        "</rect>",
        num(L, 1), num(y0 + 2, 1), num(std::max(0.5, x(rel) - L), 1), num(row - 5, 1),
        low ? " rejected" : "",
        title(fmt::format("singular value {}: {} ({} of the largest)", i + 1, sig(sv[i]),
                          sig(sv[i] / top))));
    body += text(L - 4, y0 + row - 4, std::to_string(i + 1), "end", "tick");
  }
  if (ob.threshold > 0) {
    const double xt = x(std::log10(ob.threshold));
    body += line(xt, T - 4, xt, H - B, "ref");
    // Above the bars, on the side of the line with room for the word.
    const bool right = xt + 64 < kChartWidth;
    body += text(right ? xt + 3 : xt - 3, T - 8, "threshold", right ? "start" : "end", "label");
  }
  body += text(0.5 * (L + kChartWidth - R), H - 4, "singular value / largest (log scale)", "middle",
               "axis");
  out += svg(kChartWidth, H, "singular values of the closed-form design matrix", body);
  out +=
      "<p class=\"note\">Singular values of the column-scaled closed-form design matrix. One "
      "below the threshold (red) means a direction of X the poses do not constrain.</p>\n";
  return out + std::string(kClose);
}

std::string truthSection(const Context& c) {
  std::string out = open("truth", "True errors (simulation)");
  if (!c.truth) {
    return out +
           note("No ground truth: this is not a simulated run (or the truth was not recorded).") +
           std::string(kClose);
  }
  const TruthErrors& e = *c.truth;
  KvTable rows;
  rows.row("rotation error of X [deg]", num(e.rotation_deg, 4));
  rows.row("translation error of X [mm]", num(e.translation_mm, 4));
  rows.row("corner errors A, B, C, D [mm]",
           fmt::format("{}, {}, {}, {}", num(e.corner_mm[0], 3), num(e.corner_mm[1], 3),
                       num(e.corner_mm[2], 3), num(e.corner_mm[3], 3)));
  if (c.P_error_mm) {
    rows.row("error of P [mm]", fmt::format("{} (|&#916;P| = {})", vec3(*c.P_error_mm, 3),
                                            num(c.P_error_mm->norm(), 3)));
  }
  if (c.truth_from_data && c.data->truth->sos_true_m_per_s > 0) {
    rows.row("speed of sound: true / assumed [m/s]",
             num(c.data->truth->sos_true_m_per_s, 1) + " / " + num(c.data->probe.sos_m_per_s, 1));
  }
  if (c.corner_sigma_mm) {
    const Eigen::Vector4d ratio = e.corner_mm.cwiseQuotient(*c.corner_sigma_mm);
    rows.row("true error / predicted 1-sigma, worst corner", num(ratio.maxCoeff(), 2));
  }
  out += rows.html();
  out += fmt::format(
      "<p class=\"note\">{} A consistent uncertainty puts most true corner errors below 2 "
      "predicted sigmas.</p>\n",
      c.truth_from_data ? "Computed against the ground truth stored in the data set."
                        : "As stored in the result file (the data set carries no truth).");
  return out + std::string(kClose);
}

namespace {

/// How far the collection moved the recorded poses from the robot's own reports (onto the
/// fitted TC peak, docs/collect.md "Search while moving"), when the data set keeps them
/// (docs/formats.md "Reported poses"); empty otherwise, and for a marker-frame result, whose B
/// is the tracker's pose. The move is along image y, so its length is the translation's.
std::string reportedShift(const Context& c) {
  if (c.result.pose != PoseSource::Robot) return {};
  std::size_t with = 0, moved = 0, at = 0;
  double largest = 0;
  for (std::size_t i = 0; i < c.data->observations.size(); ++i) {
    const Observation& o = c.data->observations[i];
    if (!o.reported_base_T_tool) continue;
    ++with;
    const double d = (o.base_T_tool.translation() - o.reported_base_T_tool->translation()).norm();
    if (d > 0) ++moved;
    if (d > largest) {
      largest = d;
      at = i;
    }
  }
  if (with == 0) return {};
  if (moved == 0) return fmt::format("the same on all {} observations", with);
  return fmt::format(
      "moved along image y onto the fitted TC peak on {} of {} observations, by at most {} mm "
      "({})",
      moved, with, num(largest, 3), esc(c.label(at)));
}

}  // namespace

std::string inputsSection(const Context& c) {
  KvTable rows;
  rows.row("result file", c.options.result_name.empty()
                              ? std::string("&#8212;")
                              : "<code>" + esc(c.options.result_name) + "</code>");
  rows.row("data set",
           c.data ? "<code>" + esc(c.options.data_name) + "</code>" : "none: " + c.noDataNote());
  if (c.data) {
    const Dataset& d = *c.data;
    rows.row("observations / unit of p", fmt::format("{} / {}", d.observations.size(),
                                                     d.unit == PointUnit::Pixel ? "px" : "mm"));
    rows.row("probe", fmt::format("{} elements, aperture {} mm, depth {} mm, f<sub>s</sub> {} MHz, "
                                  "SOS {} m/s",
                                  d.probe.element_count, num(d.probe.aperture_mm, 2),
                                  num(d.probe.depth_mm, 1), num(d.probe.sampling_rate_hz / 1e6, 2),
                                  num(d.probe.sos_m_per_s, 1)));
    if (!d.provenance.empty()) rows.row("data provenance", esc(d.provenance));
    if (const std::string shift = reportedShift(c); !shift.empty())
      rows.row("recorded pose vs the robot's report", shift);
  }
  if (!c.options.provenance.empty()) {
    rows.row("result provenance", esc(c.options.provenance));
  }
  if (!c.result.input_sha256.empty()) {
    rows.row("input SHA-256", "<code class=\"wrap\">" + esc(c.result.input_sha256) + "</code>");
  }
  for (const auto& [k, v] : c.options.details) rows.row(esc(k), esc(v));
  return open("inputs", "Inputs") + rows.html() + std::string(kClose);
}

}  // namespace aecal::report::detail
