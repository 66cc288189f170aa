// aecal solve: turn a recorded data set into X (tool_T_image) with its uncertainty.
// Pipeline: aecal/solve/pipeline.hpp; docs/solvers.md. Built only when aecal::solve and
// aecal::io are (partial builds without them compile this file to nothing).
#if AECAL_HAVE_SOLVE && AECAL_HAVE_IO

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/core.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "aecal/core/dataset.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/gate.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/core/result.hpp"
#include "aecal/io/io.hpp"
#include "aecal/solve/pipeline.hpp"
#include "aecal/solve/solve_options.hpp"
#include "aecal_cli/number_checks.hpp"
#include "commands.hpp"
#include "gate_cli.hpp"

namespace {

namespace fs = std::filesystem;

struct SolveArgs {
  std::string data;
  aecal::SolveOptions opt;           ///< the solve itself (aecal/solve/solve_options.hpp)
  std::string init = "closed-form";  ///< identity, closed-form or a result file
  std::string sigma;                 ///< LAT,ELEV,AX [mm]
  std::string output;
  bool json = false;                                 ///< the result JSON on standard output
  double tracker_sigma = 0;                          ///< --tracker-sigma [mm]
  const CLI::Option* tracker_sigma_given = nullptr;  ///< whether it was given
};

/// Where the human-readable summary goes: stdout, or stderr when the result JSON goes there
/// (--json, -o -), so a script reads clean JSON.
std::FILE* g_human = stdout;

void printMatrix(const Eigen::Isometry3d& X) {
  for (int r = 0; r < 3; ++r) {
    fmt::print(g_human, "    [{:10.6f} {:10.6f} {:10.6f}  {:10.4f}]\n", X(r, 0), X(r, 1), X(r, 2),
               X(r, 3));
  }
  fmt::print(g_human, "    [{:10.6f} {:10.6f} {:10.6f}  {:10.4f}]\n", 0.0, 0.0, 0.0, 1.0);
}

std::string vec4(const Eigen::Vector4d& v) {
  return fmt::format("A {:.3f}  B {:.3f}  C {:.3f}  D {:.3f}", v[0], v[1], v[2], v[3]);
}

/// The residuals of the inliers (rejected observations excluded): RMS, the median (the mean
/// of the two middle values for an even count) and the largest with its observation index.
void printResiduals(const aecal::CalibrationResult& r) {
  std::vector<std::pair<double, std::size_t>> in;  // (residual, observation)
  for (std::size_t i = 0; i < r.residuals_mm.size(); ++i) {
    if (!std::binary_search(r.rejected.begin(), r.rejected.end(), i))
      in.emplace_back(r.residuals_mm[i], i);
  }
  if (in.empty()) return;
  double ss = 0;
  for (const auto& e : in) ss += e.first * e.first;
  std::sort(in.begin(), in.end());
  const std::size_t n = in.size();
  const double median =
      n % 2 == 1 ? in[n / 2].first : 0.5 * (in[n / 2 - 1].first + in[n / 2].first);
  fmt::print(g_human,
             "residuals |B X p - P| [mm] over {} inliers: RMS {:.3f}, median {:.3f}; largest "
             "{:.3f} (observation {})\n",
             n, std::sqrt(ss / static_cast<double>(n)), median, in.back().first, in.back().second);
  if (!r.rejected.empty()) {
    std::string list;
    for (std::size_t i : r.rejected) list += (list.empty() ? "" : ", ") + std::to_string(i);
    fmt::print(g_human, "rejected as outliers ({}): observations {}\n", r.rejected.size(), list);
  }
}

void run(const SolveArgs& a) {
  const bool json_to_stdout = a.json || aecal::io::isStandardOutput(a.output);
  g_human = json_to_stdout ? stderr : stdout;
  if (!fs::exists(a.data)) {
    throw aecal::IoError("data set '" + a.data + "' does not exist; check the path");
  }
  // Before the work: no output onto an input (docs/cli.md "Output files"), and -o writable.
  aecal::io::CommandFiles files;
  files.datasetInput(a.data, "the data set (DATA)");
  if (a.init != "identity" && a.init != "closed-form") files.input(a.init, "the --init result");
  files.output(a.output, "the result (-o)");
  files.check();
  if (!a.output.empty()) aecal::io::checkOutputWritable(a.output, "the result (-o)");
  // Hashed on a second thread while parsed (docs/benchmarks.md "Input checksum").
  aecal::io::ChecksummedDataset loaded = aecal::io::readDatasetChecksummed(a.data);
  const aecal::Dataset& d = loaded.dataset;

  aecal::SolveOptions opt = a.opt;
  if (!a.sigma.empty()) opt.sigma = aecal::parseNoiseSigmas(a.sigma);
  if (a.tracker_sigma_given && a.tracker_sigma_given->count() > 0)
    opt.tracker_sigma_mm = a.tracker_sigma;
  if (a.init == "identity" || a.init == "closed-form") {
    opt.init = a.init;
  } else {
    if (!fs::exists(a.init)) {
      throw aecal::IoError("--init '" + a.init +
                           "': not 'identity', 'closed-form' or an existing result file");
    }
    opt.init = "given";
    opt.init_tool_T_image = aecal::io::readResult(a.init).tool_T_image;
  }

  aecal::SolveOutcome outcome = aecal::solveDataset(d, opt);
  aecal::CalibrationResult& r = outcome.result;
  r.input_sha256 = std::move(loaded.sha256);

  const char* unit = d.unit == aecal::PointUnit::Pixel ? "px" : "mm";
  fmt::print(g_human, "data set: {} ({} observations, p in {}{})\n", a.data, d.observations.size(),
             unit, d.provenance.empty() ? "" : ", " + d.provenance);
  fmt::print(g_human, "observability: {}\n",
             r.observability.message.empty() ? r.observability.verdict : r.observability.message);
  if (!r.observability.observable) {
    fmt::print(g_human, "no calibration: the data cannot determine X ({}); nothing written.\n",
               r.observability.verdict);
    throw aecal::cli::Exit{aecal::cli::kUnobservable};
  }

  for (const std::string& w : r.warnings) fmt::print(g_human, "warning: {}\n", w);
  const aecal::GateVerdict verdict = aecal::applyGate(r);
  aecal::cli::printGateVerdict(g_human, verdict);
  fmt::print(g_human, "solver: {} — {}, {} iterations, {:.1f} ms\n", r.summary.solver,
             r.summary.termination, r.summary.iterations, 1e3 * r.summary.wall_time_s);
  fmt::print(g_human, "  {}\n", r.summary.message);
  // The frames the pose names (aecal/core/pose_source.hpp; docs/collect.md "Tracked marker").
  const bool marker = r.pose == aecal::PoseSource::Tracker;
  fmt::print(g_human, "{}\n",
             marker ? "X = marker_T_image (image -> tracked marker) [mm]:"
                    : "X = tool_T_image (image -> tool) [mm]:");
  printMatrix(r.tool_T_image);
  fmt::print(g_human, "P = AE in the {} [mm]: ({:.4f}, {:.4f}, {:.4f})\n",
             marker ? "tracker's frame" : "robot base", r.P_base.x(), r.P_base.y(), r.P_base.z());
  if (r.scale_estimated) {
    if (d.unit == aecal::PointUnit::Pixel) {
      fmt::print(g_human, "pixel spacing [mm/px]: lateral {:.6f}, axial {:.6f}\n", r.scale.x(),
                 r.scale.y());
    } else {
      fmt::print(g_human,
                 "scale: lateral {:.6f}, axial {:.6f} (axial {:+.2f} %: an SOS error of that "
                 "size)\n",
                 r.scale.x(), r.scale.y(), 100.0 * (r.scale.y() - 1.0));
    }
  }
  printResiduals(r);
  if (r.noise_model) fmt::print(g_human, "noise model: {}\n", r.noise_model->reason);
  if (r.scale_test) fmt::print(g_human, "scale test: {}\n", r.scale_test->message);
  if (r.corner_sigma_mm) {
    fmt::print(g_human, "predicted corner sigma (covariance) [mm]: {}\n", vec4(*r.corner_sigma_mm));
  }

  nlohmann::json extra = nlohmann::json::object();
  extra["provenance"] = {{"command", "aecal solve"}, {"data", a.data},       {"solver", opt.solver},
                         {"init", a.init},           {"robust", opt.robust}, {"frame", opt.frame},
                         {"noise", opt.noise},       {"engine", opt.engine}, {"pose", opt.pose}};
  if (outcome.bootstrap) {
    const aecal::CornerSpread& b = *outcome.bootstrap;
    fmt::print(g_human, "bootstrap corner sigma ({} resamples, {} failed) [mm]: {}\n", b.solves,
               b.failed_solves, vec4(b.corner_sigma_mm));
    extra["bootstrap"] = {{"resamples", opt.bootstrap},
                          {"failed", b.failed_solves},
                          {"seed", opt.seed},
                          {"corner_sigma_mm", std::vector<double>(b.corner_sigma_mm.data(),
                                                                  b.corner_sigma_mm.data() + 4)}};
  }
  if (outcome.leave_one_out) {
    const aecal::CornerSpread& j = *outcome.leave_one_out;
    fmt::print(g_human, "leave-one-out corner sigma ({} solves) [mm]: {}\n", j.solves,
               vec4(j.corner_sigma_mm));
    extra["leave_one_out"] = {
        {"solves", j.solves},
        {"corner_sigma_mm",
         std::vector<double>(j.corner_sigma_mm.data(), j.corner_sigma_mm.data() + 4)}};
  }
  if (outcome.truth_errors) {
    const aecal::TruthErrors& e = *outcome.truth_errors;
    fmt::print(g_human,
               "true errors: rotation {:.4f} deg, translation {:.4f} mm, corners [mm] {}\n",
               e.rotation_deg, e.translation_mm, vec4(e.corner_mm));
    extra["truth_errors"] = {
        {"rotation_deg", e.rotation_deg},
        {"translation_mm", e.translation_mm},
        {"corner_mm", std::vector<double>(e.corner_mm.data(), e.corner_mm.data() + 4)}};
  }
  if (!a.output.empty() && !aecal::io::isStandardOutput(a.output)) {
    aecal::io::writeResult(r, a.output, extra);
    fmt::print(g_human, "result written to {}\n", a.output);
  }
  if (json_to_stdout) aecal::io::writeResult(r, std::string(aecal::io::kStandardOutput), extra);
  if (!r.summary.converged) {
    fmt::print(g_human, "the solver did not converge ({}); do not use this X\n",
               r.summary.termination);
    throw aecal::cli::Exit{aecal::cli::kNotConverged};
  }
  aecal::cli::exitIfNotUsable(g_human, verdict, json_to_stdout ? "standard output" : a.output);
}

[[maybe_unused]] const bool registered = aecal::cli::registerSubcommand<SolveArgs>(
    "solve", 20,
    "Solve a recorded data set for X = tool_T_image (image -> tooltip) and the AE\n"
    "position P, with the uncertainty of X and a verdict on whether the data determine "
    "it.",
    [](CLI::App* sub, const std::shared_ptr<SolveArgs>& a) {
      sub->add_option("data", a->data, "Data set (.csv with its .meta.json sidecar, or .json)")
          ->required();
      sub->add_option("--solver", a->opt.solver,
                      "auto: closed form -> RANSAC if outliers are suspected -> refinement "
                      "(default);\nclosed-form: linear, no guess; gd: the paper's gradient "
                      "descent; refine: the refinement alone\n(0.1's name 'ceres' still works)")
          ->check(CLI::IsMember({"auto", "closed-form", "gd", "refine", "ceres"}))
          ->capture_default_str();
      sub->add_option(
             "--engine", a->opt.engine,
             "The refinement's implementation: dense-lm (default, fast) or ceres "
             "(Ceres 2.1, the\nindependent cross-check; same optimum, slower; built only where "
             "libceres-dev\nwas installed: README command 2)")
          ->check(CLI::IsMember({"dense-lm", "ceres"}))
          ->capture_default_str();
      sub->add_option("--pose", a->opt.pose,
                      "Which pose is B: robot (the tooltip pose; X = tool_T_image) or tracker\n"
                      "(the tracked marker's pose, recorded by aecal collect --tracker; X =\n"
                      "marker_T_image, P in the tracker's frame: docs/collect.md \"Tracked "
                      "marker\")")
          ->check(CLI::IsMember({"robot", "tracker"}))
          ->capture_default_str();
      a->tracker_sigma_given =
          sub->add_option("--tracker-sigma", a->tracker_sigma,
                          "With --pose tracker: the tracker's error of an image point, 1-sigma "
                          "per axis in mm,\nadded to each axis of --sigma (default 0.25, an "
                          "optical tracker's; docs/solvers.md)")
              ->check(aecal::cli::nonNegativeNumber());
      sub->add_flag("--scale", a->opt.scale,
                    "Also estimate the lateral and axial scale of p (an SOS error shows as the "
                    "axial scale;\nalways on for pixel data, where it is the pixel spacing)");
      sub->add_option("--robust", a->opt.robust,
                      "Robust loss on each observation: none, huber or cauchy")
          ->check(CLI::IsMember({"none", "huber", "cauchy"}))
          ->capture_default_str();
      sub->add_option("--robust-scale", a->opt.robust_scale,
                      "Where the robust loss bends, in sigmas of the whitened residual")
          ->check(aecal::cli::positiveNumber())
          ->capture_default_str();
      sub->add_option("--frame", a->opt.frame,
                      "Residual frame: image (whitened by --sigma; efficient) or base (|B X p - "
                      "P|, the paper's)")
          ->check(CLI::IsMember({"image", "base"}))
          ->capture_default_str();
      sub->add_option("--init", a->init,
                      "Start of gd/refine: identity, closed-form, or a result JSON FILE (its X).\n"
                      "With auto, a FILE adds a refinement from it; the lower cost wins")
          ->capture_default_str();
      sub->add_option("--sigma", a->sigma,
                      "Image noise 1-sigma LAT,ELEV,AX in mm (default 0.1,0.3,0.05): the prior "
                      "noise model\n(the start of the weights; the model itself with --noise "
                      "stated or few observations)");
      sub->add_option("--noise", a->opt.noise,
                      "Noise model: auto (estimated from the residuals with >= 8 residual dof "
                      "per axis,\nelse --sigma); estimated; stated (--sigma as given)")
          ->check(CLI::IsMember({"auto", "estimated", "stated"}))
          ->capture_default_str();
      sub->add_option("--directivity", a->opt.directivity,
                      "correct: estimate the AE's directivity from the TC profiles' peaks and "
                      "move each\nsearched observation's AE off the image plane by the shift it "
                      "gives the TC peak\n(docs/solvers.md \"Directivity correction\"); "
                      "consider: keep the data as recorded\nand count the whole shift as "
                      "uncertainty. Only data with TC profiles (aecal collect)")
          ->check(CLI::IsMember({"correct", "consider"}))
          ->capture_default_str();
      sub->add_option("--outliers", a->opt.outliers,
                      "auto: RANSAC when more residuals are large than chance predicts at this "
                      "n;\nransac: always; keep: never")
          ->check(CLI::IsMember({"auto", "ransac", "keep"}))
          ->capture_default_str();
      sub->add_option("--bootstrap", a->opt.bootstrap,
                      "Also resample the observations N times and report the corner spread "
                      "(e.g. 1000)")
          ->check(aecal::cli::nonNegativeNumber());
      sub->add_flag("--leave-one-out", a->opt.leave_one_out,
                    "Also report the jackknife (leave-one-out) corner spread");
      sub->add_option("--seed", a->opt.seed, "Seed of RANSAC and the bootstrap")
          ->capture_default_str();
      sub->add_option("-o,--output", a->output,
                      "Write the result JSON here (docs/formats.md); - for standard output");
      sub->add_flag("--json", a->json,
                    "Print the result JSON on standard output (the summary goes to stderr)");
      aecal::cli::addGateOptions(sub, a->opt.gate);
      sub->footer(
          "What it prints: the observability verdict, the solver route and summary, X, P, the\n"
          "residuals |B X p - P| (RMS, median, largest, rejected observations), the predicted\n"
          "1-sigma of the image corners A-D from the covariance (what repeated calibrations\n"
          "would scatter by), optional bootstrap / leave-one-out spreads and, for simulated\n"
          "data with ground truth, the true errors.\n"
          "Noise model: residuals X^-1 B^-1 P - p in the image frame, divided by a sigma per\n"
          "axis (lateral x, elevational y = distance from the mid-plane, axial z). With at\n"
          "least 8 residual dof per axis (n - 3, or n - 11/3 with the scale) the sigmas are\n"
          "estimated from the residuals; with fewer, --sigma is used and the covariance is\n"
          "scaled up by the reduced chi-square, never down. The line 'noise model:' says\n"
          "which. Unless the scale is estimated, the lateral and axial scales are tested\n"
          "against 1 (a wrong SOS) and estimated when the data reject 1 ('scale test:').\n"
          "Verdict (the quality gate, printed first): usable, usable with care, or NOT USABLE\n"
          "when the worst corner sigma, the rotation sigma or the scales exceed their bounds,\n"
          "or the residuals many times --sigma (--max-corner-sigma, --max-rotation-sigma,\n"
          "--max-scale-ratio, --max-noise-ratio; docs/solvers.md).\n"
          "Examples:\n"
          "  aecal solve run.csv -o run.result.json\n"
          "  aecal solve run.csv --bootstrap 1000            # expected repeatability\n"
          "  aecal solve pixels.csv                          # pixel data: reports mm/px\n"
          "  aecal solve run.csv --solver gd --init identity # the paper's solver\n"
          "  aecal solve run.csv --sigma 0.1,0.5,0.03 --robust huber\n"
          "  aecal solve run.csv --json | jq .tool_T_image    # the result for a script\n"
          "  aecal solve tracked.csv --pose tracker -o m.json # X in the tracked marker's frame\n"
          "Exit status: 0 calibrated; 1 file or argument error; 3 the data cannot determine X\n"
          "(verdict printed, nothing written); 4 the solver did not converge (result written\n"
          "if -o, marked not converged); 5 calibrated but not usable by the quality gate (result\n"
          "written if -o, marked not usable; export refuses it without --force).");
      sub->callback([a] { run(*a); });
    });

}  // namespace

#endif  // aecal::solve and aecal::io available
