// `aecal solve`'s options -> PipelineOptions, shared by the CLI and the Python module.
// See aecal/solve/solve_options.hpp and docs/cli.md.
#include "aecal/solve/solve_options.hpp"

#include <cmath>
#include <cstddef>
#include <exception>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "aecal/core/error.hpp"
#include "aecal/core/pose_source.hpp"
#include "aecal/solve/bootstrap.hpp"

namespace aecal {

namespace {

void requireOneOf(const char* option, const std::string& value,
                  std::initializer_list<const char*> valid) {
  std::string list;
  for (const char* v : valid) {
    if (value == v) return;
    list.append(list.empty() ? "" : ", ").append(v);
  }
  throw InvalidArgument(std::string(option) + " '" + value + "': not one of " + list);
}

}  // namespace

NoiseSigmas parseNoiseSigmas(const std::string& text) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InvalidArgument("--sigma '" + text + "': '" + item +
                            "' is not a number; give three sigmas in mm as LAT,ELEV,AX, "
                            "e.g. --sigma 0.1,0.3,0.05");
    }
  }
  if (v.size() != 3) {
    throw InvalidArgument("--sigma '" + text + "' has " + std::to_string(v.size()) +
                          " values; give three in mm as LAT,ELEV,AX, e.g. 0.1,0.3,0.05");
  }
  return {v[0], v[1], v[2]};
}

PipelineOptions toPipelineOptions(const SolveOptions& a) {
  // "ceres" is 0.1's spelling of refine (CHANGELOG.md); accepted, not advertised.
  if (a.solver != "ceres")
    requireOneOf("--solver", a.solver, {"auto", "closed-form", "gd", "refine"});
  requireOneOf("--engine", a.engine, {"dense-lm", "ceres"});
  if (std::string why; a.engine == "ceres" && !engineAvailable(RefineEngine::Ceres, &why)) {
    throw InvalidArgument("--engine ceres: " + why);
  }
  requireOneOf("--robust", a.robust, {"none", "huber", "cauchy"});
  requireOneOf("--frame", a.frame, {"image", "base"});
  requireOneOf("--outliers", a.outliers, {"auto", "ransac", "keep"});
  requireOneOf("--init", a.init, {"identity", "closed-form", "given"});
  requireOneOf("--noise", a.noise, {"auto", "estimated", "stated"});
  requireOneOf("--directivity", a.directivity, {"correct", "consider"});
  if (!(a.robust_scale > 0)) {
    throw InvalidArgument("--robust-scale " + std::to_string(a.robust_scale) +
                          ": must be a positive number of sigmas (default 3)");
  }
  if (a.bootstrap < 0) {
    throw InvalidArgument("--bootstrap " + std::to_string(a.bootstrap) +
                          ": must be 0 (none) or a number of resamples, e.g. 1000");
  }
  PipelineOptions o;
  o.solver = *solverKindFromString(a.solver);
  o.refine.engine = a.engine == "ceres" ? RefineEngine::Ceres : RefineEngine::Dense;
  o.estimate_scale = a.scale;
  if (a.robust == "huber") o.refine.loss = RobustLoss::Huber;
  if (a.robust == "cauchy") o.refine.loss = RobustLoss::Cauchy;
  o.refine.loss_scale = a.robust_scale;
  o.refine.frame = a.frame == "base" ? ResidualFrame::Base : ResidualFrame::Image;
  if (a.sigma) {
    std::string why;
    if (!a.sigma->isValid(&why)) throw InvalidArgument("--sigma: " + why);
    o.refine.sigma = *a.sigma;
  }
  if (a.outliers == "ransac") o.outliers = OutlierPolicy::Always;
  if (a.outliers == "keep") o.outliers = OutlierPolicy::Never;
  o.ransac.seed = a.seed;
  o.noise = *noiseModeFromString(a.noise);
  o.correct_directivity = a.directivity == "correct";
  o.gate = a.gate;
  if (a.init == "identity") {
    o.init = InitKind::Identity;
  } else if (a.init == "closed-form") {
    o.init = InitKind::ClosedForm;
  } else {
    o.init = InitKind::Given;
    o.initial_tool_T_image = a.init_tool_T_image;
  }
  return o;
}

NoiseSigmas withTrackerNoise(const NoiseSigmas& s, double t) {
  const auto add = [t](double v) { return std::sqrt(v * v + t * t); };
  return {add(s.lateral_mm), add(s.elevational_mm), add(s.axial_mm)};
}

SolveOutcome solveDataset(const Dataset& dataset, const SolveOptions& a) {
  PipelineOptions o = toPipelineOptions(a);
  requireOneOf("--pose", a.pose, {"robot", "tracker"});
  const PoseSource pose = *poseSourceFromString(a.pose);
  if (a.tracker_sigma_mm && pose != PoseSource::Tracker) {
    throw InvalidArgument(
        "--tracker-sigma: the tracker's noise applies to --pose tracker only (a robot-pose "
        "solve uses no tracker pose)");
  }
  if (pose == PoseSource::Tracker) {  // docs/solvers.md "Noise in the marker frame"
    const double t = a.tracker_sigma_mm.value_or(kDefaultTrackerSigmaMm);
    if (!std::isfinite(t) || t < 0 || t > 1e3) {
      throw InvalidArgument("--tracker-sigma " + std::to_string(t) +
                            ": must be a number of mm in [0, 1000] (the tracker's error of an "
                            "image point, 1-sigma per axis; default 0.25)");
    }
    o.refine.sigma = withTrackerNoise(o.refine.sigma, t);
  }
  // The tracker's poses as B (a copy only then): fails here, before solving, without them.
  std::optional<Dataset> tracked;
  if (pose == PoseSource::Tracker) tracked = withPoses(dataset, pose);
  const Dataset& d = tracked ? *tracked : dataset;
  SolveOutcome out;
  out.result = calibrate(d, o);
  out.result.pose = pose;
  const CalibrationResult& r = out.result;
  if (r.observability.observable && r.summary.converged && (a.bootstrap > 0 || a.leave_one_out)) {
    RefineOptions ro = o.refine;
    ro.estimate_scale = r.scale_estimated;
    if (r.noise_model) {  // the weights of the final fit (docs/solvers.md "Noise model")
      const Eigen::Vector3d& w = r.noise_model->weights_mm;
      if (w.minCoeff() > 0) ro.sigma = {w[0], w[1], w[2]};
    }
    ro.probe = d.probe;
    if (a.bootstrap > 0)
      out.bootstrap = bootstrapRefine(d.observations, r, ro, a.bootstrap, a.seed);
    if (a.leave_one_out) out.leave_one_out = leaveOneOutRefine(d.observations, r, ro);
  }
  if (d.truth && r.observability.observable) {
    out.truth_errors = compareToTruth(r.tool_T_image, d.truth->tool_T_image, d.probe);
  }
  return out;
}

}  // namespace aecal
