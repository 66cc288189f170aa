// The result JSON ("format": "aecal-result", "version": 1), docs/formats.md.
#include <cmath>

#include <fmt/format.h>

#include "aecal/core/bounds.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/gate.hpp"
#include "aecal/io/result_io.hpp"
#include "detail.hpp"

namespace aecal::io {

using detail::ojson;
using nlohmann::json;

namespace {

/// Tolerance for the human-readable quaternion/translation agreeing with the matrix: the same
/// as the orthonormality tolerance, so 9 significant digits typed by hand pass.
constexpr double kConsistencyTolerance = 1e-6;

ojson numbers(const double* v, std::size_t n) {
  ojson a = ojson::array();
  for (std::size_t i = 0; i < n; ++i) a.push_back(detail::numberToJson(v[i]));
  return a;
}

template <class M>
ojson matrixRows(const M& m) {
  ojson rows = ojson::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    ojson row = ojson::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(detail::numberToJson(m(r, c)));
    rows.push_back(std::move(row));
  }
  return rows;
}

ojson summaryToJson(const SolverSummary& s) {
  return {{"solver", s.solver},
          {"converged", s.converged},
          {"iterations", s.iterations},
          {"initial_cost", detail::numberToJson(s.initial_cost)},
          {"final_cost", detail::numberToJson(s.final_cost)},
          {"termination", s.termination},
          {"message", s.message},
          {"wall_time_s", detail::numberToJson(s.wall_time_s)},
          {"cost_history", numbers(s.cost_history.data(), s.cost_history.size())}};
}

std::vector<double> numberList(const detail::JsonCursor& c) {
  const std::size_t n = c.arraySize();
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = c.element(i).numberOrNonFinite();
  return v;
}

SolverSummary summaryFromJson(const detail::JsonCursor& c) {
  c.requireObject({"solver", "converged", "iterations", "initial_cost", "final_cost", "termination",
                   "message", "wall_time_s", "cost_history"});
  SolverSummary s;
  s.solver = c.member("solver").string();
  s.converged = c.member("converged").boolean();
  if (const auto v = c.optionalMember("iterations")) {
    s.iterations = v->integer();
    if (s.iterations < 0) v->expected("a count of iterations >= 0");
  }
  if (const auto v = c.optionalMember("initial_cost")) s.initial_cost = v->numberOrNonFinite();
  if (const auto v = c.optionalMember("final_cost")) s.final_cost = v->numberOrNonFinite();
  if (const auto v = c.optionalMember("termination")) s.termination = v->string();
  if (const auto v = c.optionalMember("message")) s.message = v->string();
  if (const auto v = c.optionalMember("wall_time_s")) s.wall_time_s = v->numberOrNonFinite();
  if (const auto v = c.optionalMember("cost_history")) s.cost_history = numberList(*v);
  return s;
}

template <int N>
Eigen::Matrix<double, N, N> covarianceFromJson(const detail::JsonCursor& c) {
  const Eigen::Matrix<double, N, N> m = c.matrix<N, N>(/*allow_non_finite=*/false);
  // Symmetric to rounding: both triangles are written from the same solver output, so any
  // asymmetry beyond a relative 1e-9 is an edit error.
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    c.fail("a covariance must be symmetric");
  for (int i = 0; i < N; ++i)
    for (int k = 0; k < N; ++k)
      if (const std::string p = bounds::covarianceProblem(m(i, k)); !p.empty())
        c.element(static_cast<std::size_t>(i)).element(static_cast<std::size_t>(k)).fail(p);
  for (int i = 0; i < N; ++i) {
    if (m(i, i) < 0) {
      c.element(static_cast<std::size_t>(i))
          .element(static_cast<std::size_t>(i))
          .expected("a variance >= 0 on the diagonal");
    }
  }
  return m;
}

}  // namespace

namespace {

/// The gate's bounds and, for scripts, its verdict (docs/formats.md "gate"). Readers take the
/// bounds and recompute the verdict (aecal/core/gate.hpp), so an edited verdict cannot pass.
ojson gateToJson(const CalibrationResult& r) {
  const GateVerdict v = applyGate(r);
  return {{"max_corner_sigma_mm", r.gate.max_corner_sigma_mm},
          {"max_rotation_sigma_deg", r.gate.max_rotation_sigma_deg},
          {"max_scale_ratio", r.gate.max_scale_ratio},
          {"max_noise_ratio", r.gate.max_noise_ratio},
          {"verdict", toString(v.level)},
          {"headline", v.headline},
          {"reasons", v.reasons},
          {"worst_corner_sigma_mm", detail::numberToJson(v.worst_corner_sigma_mm)},
          {"rotation_sigma_deg", detail::numberToJson(v.rotation_sigma_deg)},
          {"noise_ratio", detail::numberToJson(v.noise_ratio)}};
}

GateCriteria gateFromJson(const detail::JsonCursor& c) {
  c.requireObject({"max_corner_sigma_mm", "max_rotation_sigma_deg", "max_scale_ratio",
                   "max_noise_ratio", "verdict", "headline", "reasons", "worst_corner_sigma_mm",
                   "rotation_sigma_deg", "noise_ratio"});
  GateCriteria g;
  if (const auto v = c.optionalMember("max_corner_sigma_mm")) g.max_corner_sigma_mm = v->finiteNumber();
  if (const auto v = c.optionalMember("max_rotation_sigma_deg"))
    g.max_rotation_sigma_deg = v->finiteNumber();
  if (const auto v = c.optionalMember("max_scale_ratio")) g.max_scale_ratio = v->finiteNumber();
  if (const auto v = c.optionalMember("max_noise_ratio")) g.max_noise_ratio = v->finiteNumber();
  if (std::string why; !g.isValid(&why)) c.fail(why);
  return g;
}

ojson resultToOrderedJson(const CalibrationResult& r) {
  const Eigen::Isometry3d& X = r.tool_T_image;
  Eigen::Quaterniond q(Eigen::Matrix3d(X.linear()));
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // canonical sign: w >= 0
  const Eigen::Vector3d t = X.translation();
  ojson stages = ojson::array();
  for (const SolverSummary& s : r.stages) stages.push_back(summaryToJson(s));
  ojson j = {
      {"format", "aecal-result"},
      {"version", kResultFormatVersion},
      // Which pose was B: "tracker" makes tool_T_image marker_T_image and P_base_mm the AE in
      // the tracker's frame (docs/formats.md "Result JSON").
      {"pose", toString(r.pose)},
      {"tool_T_image",
       {{"matrix", matrixRows(X.matrix())},
        {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
        {"translation_mm", {t.x(), t.y(), t.z()}}}},
      {"P_base_mm", numbers(r.P_base.data(), 3)},
      {"scale_xz", numbers(r.scale.data(), 2)},
      {"scale_estimated", r.scale_estimated},
      {"covariance_X", r.covariance_X ? matrixRows(*r.covariance_X) : ojson()},
      {"covariance_P_mm2", r.covariance_P ? matrixRows(*r.covariance_P) : ojson()},
      {"corner_sigma_mm", r.corner_sigma_mm ? numbers(r.corner_sigma_mm->data(), 4) : ojson()},
      {"observability",
       {{"observable", r.observability.observable},
        {"verdict", r.observability.verdict},
        {"singular_values",
         numbers(r.observability.singular_values.data(), r.observability.singular_values.size())},
        {"condition_number", detail::numberToJson(r.observability.condition_number)},
        {"threshold", detail::numberToJson(r.observability.threshold)},
        {"message", r.observability.message}}},
      {"summary", summaryToJson(r.summary)},
      {"stages", std::move(stages)},
      {"residuals_mm", numbers(r.residuals_mm.data(), r.residuals_mm.size())},
      {"rejected", r.rejected},
      {"input_sha256", r.input_sha256},
      {"warnings", r.warnings},
      {"gate", gateToJson(r)}};
  // What the default solve decided about the noise and the scales (docs/formats.md): written
  // for people and scripts, not read back (readResult ignores them, as it does extras).
  const auto vec = [](const auto& v) { return numbers(v.data(), static_cast<std::size_t>(v.size())); };
  if (r.noise_model) {
    const NoiseModelReport& n = *r.noise_model;
    j["noise_model"] = {{"model", n.model},
                        {"reason", n.reason},
                        {"stated_sigma_mm", vec(n.stated_mm)},
                        {"sigma_mm", vec(n.used_mm)},
                        {"dof_per_axis", vec(n.dof)},
                        {"resolved", n.resolved}};
  }
  if (r.directivity) {
    const DirectivityModel& d = *r.directivity;
    j["directivity_correction"] = {{"a_per_rad2", d.a},
                                   {"a_sigma_per_rad2", d.a_sigma},
                                   {"profiles", d.profiles},
                                   {"base_R_axis_image", matrixRows(d.base_R_axis_image)}};
  }
  if (r.scale_test && r.scale_test->tested) {
    const ScaleTestReport& st = *r.scale_test;
    j["scale_test"] = {{"scale", vec(st.scale)},
                       {"sigma", vec(st.sigma)},
                       {"z", vec(st.z)},
                       {"statistic", detail::numberToJson(st.statistic)},
                       {"p_value", detail::numberToJson(st.p_value)},
                       {"significant", st.significant},
                       {"implied_sos_m_per_s", detail::numberToJson(st.implied_sos_m_per_s)},
                       {"message", st.message}};
  }
  return j;
}

}  // namespace

json resultToJson(const CalibrationResult& r) {
  return detail::convertJson<json>(resultToOrderedJson(r));
}

namespace {

CalibrationResult resultFromCursor(const detail::JsonCursor& c) {
  c.checkFormat("aecal-result", kResultFormatVersion);
  CalibrationResult r;
  if (const auto p = c.optionalMember("pose")) {  // absent from older files: the robot's
    const auto pose = poseSourceFromString(p->string());
    if (!pose) p->expected("\"robot\" or \"tracker\" (the pose the solve used as B)");
    r.pose = *pose;
  }

  const detail::JsonCursor x = c.member("tool_T_image");
  x.requireObject({"matrix", "quaternion_wxyz", "translation_mm"});
  r.tool_T_image = x.member("matrix").rigidTransform();
  if (const auto qc = x.optionalMember("quaternion_wxyz")) {
    const Eigen::Vector4d wxyz = qc->vector<4>();
    if (std::abs(wxyz.norm() - 1.0) > kConsistencyTolerance) {
      qc->fail(fmt::format("the quaternion's norm is {:.9g}, expected 1 within {:g}", wxyz.norm(),
                           kConsistencyTolerance));
    }
    const Eigen::Quaterniond q(wxyz(0), wxyz(1), wxyz(2), wxyz(3));
    const double diff = (q.toRotationMatrix() - r.tool_T_image.linear()).cwiseAbs().maxCoeff();
    if (diff > kConsistencyTolerance) {
      qc->fail(fmt::format(
          "the quaternion disagrees with the matrix (max entry difference {:.3g} > {:g}); the "
          "matrix is authoritative: fix or delete the quaternion",
          diff, kConsistencyTolerance));
    }
  }
  if (const auto tc = x.optionalMember("translation_mm")) {
    const double diff = (tc->vector<3>() - r.tool_T_image.translation()).cwiseAbs().maxCoeff();
    if (diff > kConsistencyTolerance) {
      tc->fail(fmt::format(
          "translation_mm disagrees with the matrix's last column by {:.3g} mm; the matrix is "
          "authoritative: fix or delete translation_mm",
          diff));
    }
  }

  r.P_base = c.member("P_base_mm").lengthsMm<3>();
  if (const auto s = c.optionalMember("scale_xz")) {
    s->arraySize(2);
    for (std::size_t i = 0; i < 2; ++i)
      r.scale(static_cast<Eigen::Index>(i)) = s->element(i).boundedNumber(bounds::scaleProblem);
  }
  if (const auto s = c.optionalMember("scale_estimated")) r.scale_estimated = s->boolean();
  if (const auto v = c.optionalMember("covariance_X")) r.covariance_X = covarianceFromJson<6>(*v);
  if (const auto v = c.optionalMember("covariance_P_mm2"))
    r.covariance_P = covarianceFromJson<3>(*v);
  if (const auto v = c.optionalMember("corner_sigma_mm")) {
    const Eigen::Vector4d s = v->lengthsMm<4>();
    for (std::size_t i = 0; i < 4; ++i) {
      if (s(static_cast<Eigen::Index>(i)) < 0) v->element(i).expected("a sigma >= 0");
    }
    r.corner_sigma_mm = s;
  }
  if (const auto o = c.optionalMember("observability")) {
    o->requireObject(
        {"observable", "verdict", "singular_values", "condition_number", "threshold", "message"});
    r.observability.observable = o->member("observable").boolean();
    if (const auto v = o->optionalMember("verdict")) r.observability.verdict = v->string();
    if (const auto v = o->optionalMember("singular_values")) {
      r.observability.singular_values = numberList(*v);
    }
    if (const auto v = o->optionalMember("condition_number")) {
      r.observability.condition_number = v->numberOrNonFinite();
    }
    if (const auto v = o->optionalMember("threshold")) {
      r.observability.threshold = v->numberOrNonFinite();
    }
    if (const auto v = o->optionalMember("message")) r.observability.message = v->string();
  }
  if (const auto s = c.optionalMember("summary")) r.summary = summaryFromJson(*s);
  if (const auto s = c.optionalMember("stages")) {
    const std::size_t n = s->arraySize();
    for (std::size_t i = 0; i < n; ++i) r.stages.push_back(summaryFromJson(s->element(i)));
  }
  if (const auto v = c.optionalMember("residuals_mm")) {
    const std::size_t n = v->arraySize();
    for (std::size_t i = 0; i < n; ++i) {
      const detail::JsonCursor e = v->element(i);
      // A residual is a distance: finite and bounded like every length (a NaN here would
      // reach the PLUS export's Error attribute and the report).
      const double res = e.lengthMm();
      if (res < 0) e.expected("a residual norm >= 0");
      r.residuals_mm.push_back(res);
    }
  }
  if (const auto v = c.optionalMember("rejected")) {
    const std::size_t n = v->arraySize();
    for (std::size_t i = 0; i < n; ++i) {
      const detail::JsonCursor e = v->element(i);
      const std::size_t idx = e.index();
      if (!r.residuals_mm.empty() && idx >= r.residuals_mm.size()) {
        e.fail(fmt::format("observation index {} is out of range: there are {} residuals", idx,
                           r.residuals_mm.size()));
      }
      r.rejected.push_back(idx);
    }
  }
  if (const auto v = c.optionalMember("input_sha256")) r.input_sha256 = v->string();
  if (const auto v = c.optionalMember("warnings")) {
    const std::size_t n = v->arraySize();
    for (std::size_t i = 0; i < n; ++i) r.warnings.push_back(v->element(i).string());
  }
  // A file without "gate" (written before the gate existed) is judged by the defaults.
  if (const auto v = c.optionalMember("gate")) r.gate = gateFromJson(*v);
  if (const auto v = c.optionalMember("directivity_correction"); v && !v->isNull()) {
    v->requireObject({"a_per_rad2", "a_sigma_per_rad2", "profiles", "base_R_axis_image"});
    DirectivityModel d;
    const detail::JsonCursor a = v->member("a_per_rad2");
    d.a = a.finiteNumber();
    if (!(d.a >= 0)) a.expected("a curvature >= 0 [1/rad^2]");
    const detail::JsonCursor s = v->member("a_sigma_per_rad2");
    d.a_sigma = s.finiteNumber();
    if (!(d.a_sigma >= 0)) s.expected("a standard error >= 0 [1/rad^2]");
    const detail::JsonCursor n = v->member("profiles");
    d.profiles = n.integer();
    if (d.profiles < 0) n.expected("a number of profiles >= 0");
    const detail::JsonCursor m = v->member("base_R_axis_image");
    d.base_R_axis_image = m.matrix<3, 3>();
    if (const std::string why = detail::rotationProblem(d.base_R_axis_image); !why.empty())
      m.fail(why);
    r.directivity = d;
  }
  return r;
}

}  // namespace

CalibrationResult resultFromJson(const json& j, const std::string& source_name) {
  const detail::JsonSource source{source_name, {}};
  return resultFromCursor(detail::JsonCursor(j, source));
}

void writeResult(const CalibrationResult& result, const std::filesystem::path& path,
                 const json& extra) {
  ojson j = resultToOrderedJson(result);
  if (!extra.is_null()) {
    if (!extra.is_object()) {
      throw InvalidArgument(
          fmt::format("writeResult: extra must be a JSON object, got {}", extra.type_name()));
    }
    for (const auto& item : extra.items()) {
      if (j.contains(item.key())) {
        throw InvalidArgument(fmt::format(
            "writeResult: extra key \"{}\" would overwrite a result field; rename it", item.key()));
      }
      j[item.key()] = detail::convertJson<ojson>(item.value());
    }
  }
  // Nothing is written that readResult would refuse (docs/formats.md "Bounds"): a diverged
  // solve's 1e9 mm translation or NaN residual is an error now, not a file that is a dead end
  // later for export, report and evaluate.
  const std::string text = detail::prettyJson(j);
  try {
    (void)parseResult(text, path.string());
  } catch (const ParseError& e) {
    throw InvalidArgument(fmt::format(
        "refusing to write {}: the result would not read back ({}); nothing was written. The "
        "solve produced numbers outside what a calibration can be: check the data and solve "
        "again",
        path.string(), e.what()));
  }
  detail::writeTextFile(path, text);
}

CalibrationResult parseResult(std::string_view text, const std::string& source_name) {
  const detail::JsonSource source{source_name, text};
  const json j = detail::parseJsonText(text, source_name);
  return resultFromCursor(detail::JsonCursor(j, source));
}

CalibrationResult readResult(const std::filesystem::path& path) {
  return parseResult(detail::readTextFile(path, "result file"), path.string());
}

}  // namespace aecal::io
