// calibrate(): closed form -> RANSAC when outliers are suspected -> Ceres. No Ceres header here.
#include "aecal/ceres/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "aecal/core/closed_form.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/observability.hpp"

namespace aecal {
namespace {

/// Median of the chi distribution with 3 degrees of freedom: sqrt(2.36597).
constexpr double kChi3Median = 1.53817;

Eigen::Vector3d meanReconstruction(const std::vector<Observation>& obs,
                                   const Eigen::Isometry3d& tool_T_image,
                                   const Eigen::Vector2d& scale) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Observation& o : obs) {
    mean += o.base_T_tool * (tool_T_image * scaledImagePoint(o.p_image, scale));
  }
  return obs.empty() ? mean : Eigen::Vector3d(mean / static_cast<double>(obs.size()));
}

/// A start for an iterative solver: X given, P the mean reconstruction, scale 1.
CalibrationResult startAt(const std::vector<Observation>& obs, const Eigen::Isometry3d& X) {
  CalibrationResult r;
  r.tool_T_image = X;
  r.P_base = meanReconstruction(obs, X, r.scale);
  return r;
}

std::vector<Observation> subset(const std::vector<Observation>& obs,
                                const std::vector<std::size_t>& idx) {
  std::vector<Observation> out;
  out.reserve(idx.size());
  for (std::size_t i : idx) out.push_back(obs[i]);
  return out;
}

/// The result for data that cannot determine X: the verdict, no matrix.
CalibrationResult unobservable(const Observability& ob, std::vector<SolverSummary> stages,
                               const std::string& solver) {
  CalibrationResult r;
  r.observability = ob;
  r.stages = std::move(stages);
  r.summary.solver = solver;
  r.summary.converged = false;
  r.summary.termination = "unobservable";
  r.summary.message = "the data cannot determine X: " + ob.message;
  return r;
}

void fillResidualsAll(const std::vector<Observation>& obs, CalibrationResult& r) {
  r.residuals_mm.clear();
  r.residuals_mm.reserve(obs.size());
  for (const Observation& o : obs) {
    r.residuals_mm.push_back(baseResidualMm(o, r.tool_T_image, r.P_base, r.scale).norm());
  }
}

CalibrationResult runAuto(const std::vector<Observation>& obs, const PipelineOptions& o,
                          const RefineOptions& ro, bool estimate_scale) {
  ClosedFormOptions cfo;
  cfo.estimate_scale = estimate_scale;
  const CalibrationResult cf = solveClosedForm(obs, cfo);
  std::vector<SolverSummary> stages = cf.stages;
  if (!cf.observability.observable) return unobservable(cf.observability, stages, "auto");

  // Outlier test on the closed form, with the threshold scaled up when the bulk of the
  // residuals says the noise is larger than the stated sigmas (else every point is an outlier).
  const double k = std::max(1.0, noiseScaleFactor(obs, cf, ro.sigma));
  double worst = 0;
  for (const Observation& ob : obs) {
    worst =
        std::max(worst, whitenedResidualNorm(ob, cf.tool_T_image, cf.P_base, ro.sigma, cf.scale));
  }
  const bool suspected = worst > o.outlier_threshold_sigma * k;
  const bool run_ransac = o.outliers == OutlierPolicy::Always ||
                          (o.outliers == OutlierPolicy::WhenSuspected && suspected);

  std::vector<std::size_t> inliers(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) inliers[i] = i;
  CalibrationResult start = cf;
  std::string route = "closed form";
  if (run_ransac) {
    RansacOptions rs = o.ransac;
    rs.sigma.lateral_mm = ro.sigma.lateral_mm * k;
    rs.sigma.elevational_mm = ro.sigma.elevational_mm * k;
    rs.sigma.axial_mm = ro.sigma.axial_mm * k;
    rs.threshold_sigma = o.outlier_threshold_sigma;
    rs.estimate_scale = estimate_scale;
    RansacResult rr = ransac(obs, rs);
    stages.push_back(rr.summary);
    if (rr.found) {
      inliers = rr.inliers;
      start = rr.model;
      route += " -> RANSAC (" + std::to_string(rr.rejected.size()) + " rejected)";
    } else {
      route += " -> RANSAC (" + rr.summary.termination + ", all observations kept)";
    }
  }
  const std::vector<Observation> work = inliers.size() == obs.size() ? obs : subset(obs, inliers);

  CalibrationResult best = refine(work, start, ro);
  stages.push_back(best.summary);
  // The refinement stage keeps its name "ceres" (--solver ceres); the route names the engine.
  route += ro.engine == RefineEngine::Ceres ? " -> Ceres" : " -> refinement";
  if (o.init == InitKind::Given) {
    CalibrationResult s = startAt(work, o.initial_tool_T_image);
    s.scale = start.scale;
    CalibrationResult alt = refine(work, s, ro);
    stages.push_back(alt.summary);
    if (alt.summary.final_cost < best.summary.final_cost && alt.summary.converged) {
      best = std::move(alt);
      route += " (from the given guess, lower cost than from the closed form)";
    } else {
      route += " (from the closed form; the given guess reached cost " +
               solver_detail::formatNumber(alt.summary.final_cost) + ")";
    }
  }

  CalibrationResult out = best;
  out.observability = cf.observability;
  out.stages = stages;
  fillResidualsAll(obs, out);
  out.rejected.clear();
  for (std::size_t i = 0, j = 0; i < obs.size(); ++i) {
    if (j < inliers.size() && inliers[j] == i) {
      ++j;
    } else {
      out.rejected.push_back(i);
    }
  }
  SolverSummary& s = out.summary;
  const SolverSummary ceres_summary = best.summary;
  s.solver = "auto";
  s.iterations = 0;
  for (const SolverSummary& st : stages) s.iterations += st.iterations;
  s.message = route + ". " + ceres_summary.message;
  if (k > 1.0) {
    s.message += "; residuals suggest the noise is " + solver_detail::formatNumber(k) +
                 "x the stated sigmas (outlier threshold scaled to match)";
  }
  return out;
}

}  // namespace

const char* toString(SolverKind kind) {
  switch (kind) {
    case SolverKind::Auto:
      return "auto";
    case SolverKind::ClosedForm:
      return "closed-form";
    case SolverKind::GradientDescent:
      return "gd";
    case SolverKind::Ceres:
      return "ceres";
  }
  return "auto";
}

std::optional<SolverKind> solverKindFromString(std::string_view name) {
  for (SolverKind k :
       {SolverKind::Auto, SolverKind::ClosedForm, SolverKind::GradientDescent, SolverKind::Ceres}) {
    if (name == toString(k)) return k;
  }
  return std::nullopt;
}

bool PipelineOptions::isValid(std::string* why) const {
  if (!refine.isValid(why)) return false;
  if (std::string w; !gate.isValid(&w)) {
    if (why) *why = "gate." + w;
    return false;
  }
  if (!(outlier_threshold_sigma > 0) || !std::isfinite(outlier_threshold_sigma)) {
    if (why)
      *why =
          "outlier_threshold_sigma = " + std::to_string(outlier_threshold_sigma) + " must be > 0";
    return false;
  }
  if (!initial_tool_T_image.matrix().allFinite()) {
    if (why) *why = "initial_tool_T_image is not finite";
    return false;
  }
  RansacOptions rs = ransac;
  rs.sigma = refine.sigma;
  rs.threshold_sigma = outlier_threshold_sigma;
  if (!rs.isValid(why)) return false;
  return gd.isValid(why);
}

double noiseScaleFactor(const std::vector<Observation>& observations,
                        const CalibrationResult& result, const NoiseSigmas& sigma) {
  if (observations.empty()) return 1.0;
  std::vector<double> e;
  e.reserve(observations.size());
  for (const Observation& o : observations) {
    e.push_back(whitenedResidualNorm(o, result.tool_T_image, result.P_base, sigma, result.scale));
  }
  auto mid = e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2);
  std::nth_element(e.begin(), mid, e.end());
  return *mid / kChi3Median;
}

namespace {
CalibrationResult runSolver(const Dataset& dataset, const PipelineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.isValid(&why)) throw InvalidArgument("calibrate: " + why);
  const std::vector<Observation>& obs = dataset.observations;
  solver_detail::checkFinite(obs);
  const bool estimate_scale = options.estimate_scale || dataset.unit == PointUnit::Pixel;
  RefineOptions ro = options.refine;
  ro.estimate_scale = estimate_scale;
  ro.probe = dataset.probe;

  CalibrationResult out;
  const std::string name = toString(options.solver);
  if (options.solver == SolverKind::Auto) {
    out = runAuto(obs, options, ro, estimate_scale);
  } else {
    ClosedFormOptions cfo;
    cfo.estimate_scale = estimate_scale;
    const bool need_cf =
        options.solver == SolverKind::ClosedForm || options.init == InitKind::ClosedForm;
    const CalibrationResult cf = need_cf ? solveClosedForm(obs, cfo) : CalibrationResult{};
    const Observability ob = need_cf ? cf.observability : assessObservability(obs, estimate_scale);
    std::vector<SolverSummary> stages = need_cf ? cf.stages : std::vector<SolverSummary>{};
    if (!ob.observable) return unobservable(ob, stages, name);
    if (options.solver == SolverKind::ClosedForm) {
      out = cf;
    } else {
      CalibrationResult start;
      if (options.init == InitKind::ClosedForm) {
        start = cf;
      } else {
        start = startAt(obs, options.init == InitKind::Given ? options.initial_tool_T_image
                                                             : Eigen::Isometry3d::Identity());
      }
      if (options.solver == SolverKind::GradientDescent) {
        if (estimate_scale) {
          throw InvalidArgument(
              "calibrate: gradient descent cannot estimate the image scale (pixel data or "
              "--scale); use the auto, ceres or closed-form solver");
        }
        out = solveGradientDescent(obs, start.tool_T_image, options.gd);
      } else {
        out = refine(obs, start, ro);
      }
      stages.push_back(out.summary);
      out.stages = stages;
      out.observability = ob;
    }
  }
  out.summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

CalibrationResult calibrate(const Dataset& dataset, const PipelineOptions& options) {
  CalibrationResult out = runSolver(dataset, options);
  out.warnings = dataset.warnings;  // the reader's repairs travel with the result (gate.hpp)
  out.gate = options.gate;
  return out;
}

}  // namespace aecal
