// calibrate(): closed form -> RANSAC when outliers are suspected -> Ceres. No Ceres header here.
#include "aecal/solve/pipeline.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "aecal/core/closed_form.hpp"
#include "aecal/core/directivity.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/core/observability.hpp"
#include "noise_model.hpp"

namespace aecal {
namespace {

using detail::Components;
using detail::fixed;
using detail::kNoiseFloor;
using detail::Matrix11;
using detail::quantisationFloorMm;
using detail::robustAxisSigmas;
using detail::scaleMessage;
using detail::scaleTest;
using detail::sigmaText;
using detail::TestSigmas;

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

/// The fit is re-run with the estimated sigmas as weights when their proportions differ from
/// the weights' by more than this factor (max ratio / min ratio). Weights off by a factor r
/// between two equally informative groups keep an efficiency of 4r / (1 + r)^2: 0.89 at 2,
/// i.e. at most ~6 % in sigma (the re-solve would cost the default solve a third of its time
/// on 50 observations, docs/benchmarks.md); the covariance is the sandwich of the weights
/// used either way, so it is right whether or not the fit is re-run.
constexpr double kResolveRatio = 2.0;

CalibrationResult runAuto(const std::vector<Observation>& obs, const PipelineOptions& o,
                          const RefineOptions& ro_in, bool estimate_scale) {
  ClosedFormOptions cfo;
  cfo.estimate_scale = estimate_scale;
  const CalibrationResult cf = solveClosedForm(obs, cfo);
  std::vector<SolverSummary> stages = cf.stages;
  if (!cf.observability.observable) return unobservable(cf.observability, stages, "auto");
  RefineOptions ro = ro_in;

  // The noise model (docs/solvers.md "Noise model"): estimated from the residuals when there
  // are at least min_noise_dof residual degrees of freedom per axis, n - k/3.
  const int k_params = estimate_scale ? 11 : 9;
  // Readings on the element (and sample) grid: no sigma estimate below their rounding's
  // spread, in the outlier test as in the noise model (docs/solvers.md "Noise model").
  const Eigen::Vector3d grid_floor_mm = quantisationFloorMm(obs, ro.probe);
  const bool image_plain = ro.frame == ResidualFrame::Image && ro.loss == RobustLoss::None;
  auto dofPerAxis = [&](std::size_t n) { return static_cast<double>(n) - k_params / 3.0; };
  // CovarianceScaling::Known declares the stated sigmas true: auto then keeps them.
  const bool known = ro.covariance_scaling == CovarianceScaling::Known;
  auto wantEstimate = [&](std::size_t n) {
    if (!image_plain || o.noise == NoiseMode::Stated) return false;
    if (known && o.noise == NoiseMode::Auto) return false;
    return o.noise == NoiseMode::Estimated ? dofPerAxis(n) >= 1.0
                                           : dofPerAxis(n) >= o.min_noise_dof;
  };

  // Outlier test on the closed form: per-axis robust sigmas from its residuals when the noise
  // is estimated, else the stated sigmas scaled up by the bulk of the residuals (else every
  // point is an outlier); then are there more large residuals than chance predicts at this n?
  NoiseSigmas test_sigma = ro.sigma;
  double k = 1.0, test_dof = 0.0;  // 0: the sigmas are taken as known
  if (wantEstimate(obs.size())) {
    const TestSigmas ts = robustAxisSigmas(obs, cf, k_params, ro.sigma, grid_floor_mm);
    test_sigma = ts.sigma;
    test_dof = ts.dof;
  } else {
    k = std::max(1.0, noiseScaleFactor(obs, cf, ro.sigma));
    test_sigma = {ro.sigma.lateral_mm * k, ro.sigma.elevational_mm * k, ro.sigma.axial_mm * k};
  }
  // A searched collection not (yet) corrected for the AE's directivity has its tilted
  // observations off the plane by design: that shift is allowed on top of the elevational
  // sigma, else its few tilted observations stand out against the many untilted ones
  // (docs/solvers.md "Outliers").
  std::vector<double> directivity_mm =
      detail::uncorrectedDirectivityShiftMm(obs, cf.tool_T_image.linear());
  for (double& a : directivity_mm) a = std::abs(a);
  std::vector<double> norms;
  norms.reserve(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    norms.push_back(whitenedResidualNorm(obs[i], cf.tool_T_image, cf.P_base,
                                         withElevationalAllowance(test_sigma, directivity_mm[i]),
                                         cf.scale));
  }
  const OutlierEvidence evidence = outlierEvidence(std::move(norms), o.outlier_alpha, test_dof);
  const bool run_ransac = o.outliers == OutlierPolicy::Always ||
                          (o.outliers == OutlierPolicy::WhenSuspected && evidence.suspected);

  std::vector<std::size_t> inliers(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) inliers[i] = i;
  CalibrationResult start = cf;
  std::string route = "closed form";
  if (run_ransac) {
    RansacOptions rs = o.ransac;
    rs.sigma = test_sigma;
    rs.elevational_allowance_mm = directivity_mm;
    rs.threshold_sigma = o.outlier_threshold_sigma;
    rs.estimate_scale = estimate_scale;
    RansacResult rr = ransac(obs, rs);
    stages.push_back(rr.summary);
    std::string why = o.outliers == OutlierPolicy::Always
                          ? "always"
                          : std::to_string(evidence.count) +
                                " residual(s) >= " + detail::formatNumber(evidence.at_sigma) +
                                " sigma, chance p = " + detail::formatNumber(evidence.p_value);
    if (rr.found) {
      inliers = rr.inliers;
      start = rr.model;
      route += " -> RANSAC (" + why + "; " + std::to_string(rr.rejected.size()) + " rejected)";
    } else {
      route += " -> RANSAC (" + why + "; " + rr.summary.termination + ", all observations kept)";
    }
  }
  std::vector<Observation> work = inliers.size() == obs.size() ? obs : detail::subset(obs, inliers);
  const bool estimate_noise = wantEstimate(work.size());
  if (estimate_noise) ro.compute_covariance = false;  // the sandwich below replaces it

  CalibrationResult best = refine(work, start, ro);
  stages.push_back(best.summary);
  // The refinement stage's summary is named by the engine that ran (refine.cpp); the route
  // says "refinement" for the default engine and names Ceres when it ran.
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
               detail::formatNumber(alt.summary.final_cost) + ")";
    }
  }

  // The AE's directivity puts a searched observation's TC peak off the geometric mid-plane by
  // a shift its profile and the collection's peak TCs predict: corrected, then re-solved warm
  // (docs/solvers.md "Directivity correction"). `residual_obs` are what the residuals and
  // the rejected list are of: obs, corrected where the correction applies.
  std::vector<Observation> corrected_obs;
  std::optional<DirectivityCorrection> directivity;
  if (o.correct_directivity && best.summary.converged) {
    directivity = estimateDirectivityCorrection(work, best.tool_T_image.linear());
    if (directivity) {
      std::vector<Observation> moved = withDirectivityCorrection(work, *directivity);
      CalibrationResult again = refine(moved, best, ro);
      stages.push_back(again.summary);
      if (again.summary.converged) {
        best = std::move(again);
        work = std::move(moved);
        corrected_obs = obs;
        for (std::size_t j = 0; j < work.size(); ++j) corrected_obs[inliers[j]] = work[j];
        route += " -> " + directivity->text + " -> refinement";
      } else {
        directivity.reset();
        route += " -> directivity correction dropped (its refinement did not converge)";
      }
    }
  }
  const std::vector<Observation>& residual_obs = directivity ? corrected_obs : obs;

  // Noise model and scale test at the refined solution.
  NoiseModelReport nm;
  nm.stated_mm = ro_in.sigma.vector();
  nm.dof = Eigen::Vector3d::Constant(dofPerAxis(work.size()));
  std::string noise_note, scale_note;
  bool scale_applied = false;
  std::optional<ScaleTestReport> scale_test;
  if (image_plain && best.summary.converged) {
    int kp = best.scale_estimated ? 11 : 9;
    Components comp(work, best, ro, kp, estimate_noise);
    Eigen::Vector3d ratio = Eigen::Vector3d::Ones();
    auto estimated = [&](const Components& c) -> Eigen::Vector3d {
      return c.estimate(ro.sigma).cwiseMax(grid_floor_mm);
    };
    auto noiseRatio = [&](const Components& c) -> Eigen::Vector3d {
      if (estimate_noise) return estimated(c).cwiseQuotient(ro.sigma.vector());
      // Stated: CovarianceScaling as refine() applies it, uniform over the axes.
      const double dof = 3.0 * static_cast<double>(work.size()) - c.k;
      const double chi2 = dof > 0 ? c.c.sum_sq.sum() / dof : 1.0;
      double f = 1.0;
      if (ro.covariance_scaling == CovarianceScaling::Estimated) f = chi2;
      if (ro.covariance_scaling == CovarianceScaling::Conservative) f = std::max(1.0, chi2);
      return Eigen::Vector3d::Constant(std::sqrt(f));
    };
    ratio = noiseRatio(comp);
    if (estimate_noise && ratio.maxCoeff() > kResolveRatio * ratio.minCoeff()) {
      // The weights' proportions were off by more than 2x: re-solve once, warm, with the
      // estimate (docs/solvers.md "Noise model").
      const Eigen::Vector3d est = estimated(comp);
      ro.sigma = {est[0], est[1], est[2]};
      best = refine(work, best, ro);
      stages.push_back(best.summary);
      comp = Components(work, best, ro, kp, estimate_noise);
      ratio = noiseRatio(comp);
      nm.resolved = true;
    }
    const bool test = o.test_scale && !best.scale_estimated;
    if (test && best.summary.converged) {
      // The same pass (its scale columns are always filled), the same noise model.
      scale_test = scaleTest(comp.c, ratio, o.scale_test_alpha);
      if (scale_test->significant) {
        RefineOptions rs = ro;
        rs.estimate_scale = true;
        CalibrationResult s0 = best;
        s0.scale = scale_test->scale;
        CalibrationResult scaled = refine(work, s0, rs);
        stages.push_back(scaled.summary);
        if (scaled.summary.converged) {
          best = std::move(scaled);
          ro = rs;
          kp = 11;
          comp = Components(work, best, ro, kp);  // inverted: the scale's sigma below
          ratio = noiseRatio(comp);
          scale_applied = true;
          route += " -> scale test rejected 1 -> refinement with scale";
          // Report the estimate of the fit with the scale and its sigma under the noise model.
          if (const auto C = comp.covariance(ratio)) {
            scale_test->scale = best.scale;
            scale_test->sigma =
                best.scale.cwiseProduct(Eigen::Vector2d((*C)(9, 9), (*C)(10, 10)).cwiseSqrt());
            scale_test->z = (best.scale - Eigen::Vector2d::Ones()).cwiseQuotient(scale_test->sigma);
          }
        }
      }
      scale_test->message = scaleMessage(*scale_test, o.scale_test_alpha, ro.probe);
    }
    nm.dof = comp.redundancy;
    nm.used_mm = ro.sigma.vector().cwiseProduct(ratio);
    if (estimate_noise) {
      nm.model = "estimated";
      nm.reason =
          "estimated from the residuals (variance components, " +
          fixed(comp.redundancy.minCoeff(), 1) + " residual dof per axis" +
          (o.noise == NoiseMode::Estimated ? ", as requested"
                                           : " >= " + detail::formatNumber(o.min_noise_dof)) +
          "): " + sigmaText(nm.used_mm) + "; stated " + sigmaText(nm.stated_mm);
      if (comp.redundancy.minCoeff() < o.min_noise_dof) {
        nm.reason += " (few dof: the estimate is rough)";
      }
      const Eigen::Vector3d raw = comp.estimate(ro.sigma);
      for (int a : {0, 2}) {
        if (grid_floor_mm[a] > raw[a]) {
          nm.reason += std::string("; ") + (a == 0 ? "lateral" : "axial") + " raised from " +
                       fixed(raw[a], 3) + " to the rounding of its " +
                       (a == 0 ? "element" : "sample") + " grid, " + fixed(grid_floor_mm[a], 3) +
                       " mm (q / sqrt 12: repeated positions share their rounding)";
        }
      }
      if (auto C = comp.covariance(ratio)) {
        // Errors shared by a searched collection leave no residual: added as consider
        // parameters (docs/solvers.md "Mid-plane systematic").
        if (const auto sys =
                midPlaneSystematic(work, best, ro, comp, directivity ? &*directivity : nullptr)) {
          *C += sys->covariance;
          nm.reason += sys->text;
        }
        best.covariance_X = Eigen::Matrix<double, 6, 6>(C->topLeftCorner<6, 6>());
        best.covariance_P = Eigen::Matrix3d(C->block<3, 3>(6, 6));
        best.corner_sigma_mm = cornerSigmaMm(best.tool_T_image, *best.covariance_X, ro.probe);
      } else {
        best.covariance_X.reset();
        best.covariance_P.reset();
        best.corner_sigma_mm.reset();
        noise_note = "; covariance not computed: the Jacobian is rank deficient at the solution";
      }
    } else {
      nm.model = "stated";
      if (o.noise == NoiseMode::Stated || known) {
        nm.reason = std::string("stated, as requested (") +
                    (known ? "covariance scaling Known" : "--noise stated") +
                    "): " + sigmaText(nm.stated_mm);
      } else {
        nm.reason = "too few observations to estimate the noise (" +
                    fixed(dofPerAxis(work.size()), 1) + " residual dof per axis < " +
                    detail::formatNumber(o.min_noise_dof) +
                    "): the uncertainty rests on the stated sigmas, " + sigmaText(nm.stated_mm);
      }
      if (ratio[0] > 1.0) {
        nm.reason += ", scaled by " + detail::formatNumber(ratio[0]) + " (reduced chi-square " +
                     detail::formatNumber(ratio[0] * ratio[0]) + ")";
      }
    }
  } else {
    nm.model = "stated";
    nm.used_mm = nm.stated_mm;
    nm.reason = image_plain ? "stated: the refinement did not converge"
                            : std::string(
                                  "stated: the noise is estimated only for the "
                                  "image-frame residual without a robust loss");
  }

  CalibrationResult out = best;
  out.observability = cf.observability;
  out.stages = stages;
  fillResidualsAll(residual_obs, out);
  out.rejected.clear();
  for (std::size_t i = 0, j = 0; i < obs.size(); ++i) {
    if (j < inliers.size() && inliers[j] == i) {
      ++j;
    } else {
      out.rejected.push_back(i);
    }
  }
  nm.weights_mm = ro.sigma.vector();
  out.noise_model = nm;
  if (directivity) out.directivity = directivity->model;
  out.scale_test = scale_test;
  SolverSummary& s = out.summary;
  const SolverSummary ceres_summary = best.summary;
  s.solver = "auto";
  s.iterations = 0;
  for (const SolverSummary& st : stages) s.iterations += st.iterations;
  s.message = route + ". " + ceres_summary.message + noise_note + "; noise model " + nm.reason;
  if (k > 1.0) {
    s.message += "; closed-form residuals suggest the noise is " + detail::formatNumber(k) +
                 "x the stated sigmas (outlier threshold scaled to match)";
  }
  if (scale_test) s.message += "; scale test: " + scale_test->message;
  (void)scale_applied;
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
    case SolverKind::Refine:
      return "refine";
  }
  return "auto";
}

const char* toString(NoiseMode mode) {
  switch (mode) {
    case NoiseMode::Auto:
      return "auto";
    case NoiseMode::Estimated:
      return "estimated";
    case NoiseMode::Stated:
      return "stated";
  }
  return "auto";
}

std::optional<NoiseMode> noiseModeFromString(std::string_view name) {
  for (NoiseMode m : {NoiseMode::Auto, NoiseMode::Estimated, NoiseMode::Stated}) {
    if (name == toString(m)) return m;
  }
  return std::nullopt;
}

std::optional<SolverKind> solverKindFromString(std::string_view name) {
  for (SolverKind k : {SolverKind::Auto, SolverKind::ClosedForm, SolverKind::GradientDescent,
                       SolverKind::Refine}) {
    if (name == toString(k)) return k;
  }
  if (name == "ceres") return SolverKind::Refine;  // 0.1's name (CHANGELOG.md)
  return std::nullopt;
}

bool PipelineOptions::isValid(std::string* why) const {
  if (!refine.isValid(why)) return false;
  if (std::string w; !gate.isValid(&w)) {
    if (why) *why = "gate." + w;
    return false;
  }
  if (!(outlier_alpha > 0 && outlier_alpha < 1)) {
    if (why) *why = "outlier_alpha = " + std::to_string(outlier_alpha) + " must be in (0, 1)";
    return false;
  }
  if (!(scale_test_alpha > 0 && scale_test_alpha < 1)) {
    if (why) *why = "scale_test_alpha = " + std::to_string(scale_test_alpha) + " must be in (0, 1)";
    return false;
  }
  if (!(min_noise_dof >= 1) || !std::isfinite(min_noise_dof)) {
    if (why) *why = "min_noise_dof = " + std::to_string(min_noise_dof) + " must be >= 1";
    return false;
  }
  if (noise == NoiseMode::Estimated &&
      (refine.frame != ResidualFrame::Image || refine.loss != RobustLoss::None)) {
    if (why)
      *why =
          "the noise can be estimated only for the image-frame residual without a robust loss "
          "(drop --frame base / --robust, or use --noise auto or stated)";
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
  detail::checkFinite(obs);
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
              "--scale); use the auto, refine or closed-form solver");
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
  if (out.scale_estimated && !(out.scale.minCoeff() > 0)) {
    // Only the closed form can get here (the refinement keeps the scale positive in log
    // space): a non-positive spacing is not a calibration.
    out.summary.converged = false;
    out.summary.termination = "non-positive scale";
    out.summary.message = "the " + name + " solver estimated a non-positive scale (" +
                          detail::formatNumber(out.scale.x()) + ", " +
                          detail::formatNumber(out.scale.y()) +
                          "): the data are too poor for the scale; use --solver auto or refine";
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
