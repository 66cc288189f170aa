// aecal check on the simulator (docs/collect.md "Rechecking a calibration"). Per run (seed s):
// a quick-protocol calibration of a fresh world; a check of the unchanged probe; a remount of
// the probe (World::remount(), holder.remount_min_mm = remount_max_mm = --remount-mm,
// remount_deg = --remount-deg); a check of the remounted probe (and its update when drifted);
// a full quick recalibration of the remounted probe. Also, before the remount, a check against a
// stored P moved by 2 mm (the AE moved, not the probe): called drifted, and is it told apart? Reported over the runs: the verdicts of
// both checks (false-alarm rate, detection rate, "cannot tell"), poses and time per check
// (simulated and wall), and the largest image-corner error of the updated X against the
// recalibration and against the truth (and the old X's, for scale).
//
// --no-parent-data checks with the stored covariance blocks as independent (what a check does
// without the parent's data set) instead of the joint covariance from the data set.
// AECAL_BENCH_NO_DIRECTIVITY_CORRECTION=1 re-solves each calibration without the directivity
// correction (docs/solvers.md "Directivity correction"), so its checks compare as recorded.
// AECAL_BENCH_VERBOSE=1 prints each check's test on stderr (as bench_collect and bench_adaptive
// print their details; docs/benchmarks.md "Recheck of a calibration").
//
//   bench_check [--runs N] [--poses N] [--remount-mm MM] [--remount-deg DEG] [--no-parent-data]
//               [--journal-dir DIR]
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <unistd.h>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "aecal/collect/check.hpp"
#include "aecal/collect/session.hpp"
#include "aecal/core/gate.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/sim/world.hpp"
#include "aecal/solve/pipeline.hpp"

namespace fs = std::filesystem;
using namespace aecal;
using namespace aecal::collect;

namespace {

double largestCornerMm(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B,
                       const ProbeGeometry& probe) {
  const TruthErrors e = compareToTruth(A, B, probe);
  return e.corner_mm.maxCoeff();
}

struct CheckNumbers {
  CheckVerdict verdict = CheckVerdict::CannotTell;
  std::size_t poses = 0;
  double sim_s = 0, wall_s = 0;
  double p_value = 1, power = 0, statistic = 0, rest_p = 1;
  std::optional<Eigen::Isometry3d> updated;
  bool updated_usable = false;
};

CheckNumbers check(sim::World& w, const CheckPrior& prior, const CollectOptions& opt,
                   const fs::path& journal, std::optional<std::size_t> poses) {
  const CheckOptions co;
  const auto t0 = std::chrono::steady_clock::now();
  const double s0 = w.nowS();
  const CheckPlan plan = planCheck(prior, w.teach(), co, poses);
  Session s = Session::start(journal, {w.robot(), w.ae(), w.clock()}, plan.protocol, plan.teach,
                             checkCollectOptions(opt), nlohmann::json::object());
  const CheckRun run = runCheck(s, prior, co, GateCriteria{});
  CheckNumbers n;
  n.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  n.sim_s = w.nowS() - s0;
  n.poses = plan.poses;
  if (!run.outcome) {
    std::fprintf(stderr, "check paused: %s\n", run.session.report.message.c_str());
    return n;
  }
  n.verdict = run.outcome->verdict;
  if (std::getenv("AECAL_BENCH_VERBOSE"))
    std::fprintf(stderr,
                 "T %.1f thr %.1f k %zu dof %.1f p %.3g power %.3f lambda %.1f joint %d rest %.1f "
                 "k %zu p %.3g by axis %.1f %.1f %.1f\n",
                 run.outcome->test.statistic, run.outcome->test.threshold, run.outcome->test.k,
                 run.outcome->test.dof, run.outcome->test.p_value, run.outcome->test.power,
                 run.outcome->test.noncentrality, int(prior.joint),
                 run.outcome->test.rest_statistic, run.outcome->test.rest_k,
                 run.outcome->test.rest_p_value, run.outcome->test.rest_by_axis.x(),
                 run.outcome->test.rest_by_axis.y(), run.outcome->test.rest_by_axis.z());
  n.p_value = run.outcome->test.p_value;
  n.statistic = run.outcome->test.statistic;
  n.rest_p = run.outcome->test.rest_p_value;
  n.power = run.outcome->test.power;
  if (run.outcome->updated) {
    n.updated = run.outcome->updated->tool_T_image;
    n.updated_usable = applyGate(*run.outcome->updated).usable();
  }
  return n;
}

std::optional<CalibrationResult> calibrateWorld(sim::World& w, const CollectOptions& opt,
                                                const fs::path& journal, Dataset* data) {
  Session s = Session::start(journal, {w.robot(), w.ae(), w.clock()}, quickProtocol(), w.teach(),
                             opt, nlohmann::json::object());
  SessionResult r = s.run();
  if (data) *data = r.dataset;
  return r.result;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 50;
  std::optional<std::size_t> poses;
  double remount_mm = 1.0, remount_deg = 1.0;
  bool parent_data = true;
  fs::path dir = fs::temp_directory_path() / ("aecal_bench_check_" + std::to_string(::getpid()));
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--runs") runs = std::stoi(next());
    else if (a == "--poses") poses = std::stoul(next());
    else if (a == "--remount-mm") remount_mm = std::stod(next());
    else if (a == "--remount-deg") remount_deg = std::stod(next());
    else if (a == "--journal-dir") dir = next();
    else if (a == "--no-parent-data") parent_data = false;
    else {
      std::fprintf(stderr,
                   "usage: bench_check [--runs N] [--poses N] [--remount-mm MM] [--remount-deg "
                   "DEG] [--no-parent-data] [--journal-dir DIR]\n");
      return 2;
    }
  }
  fs::create_directories(dir);
  int fa = 0, fa_cannot = 0, det = 0, det_cannot = 0, ok_runs = 0, upd_usable = 0, upd = 0;
  int fa_known_noise = 0, rest_same = 0, rest_moved = 0;  // what a remount does not explain
  int ae_drifted = 0, ae_flagged = 0;  // the AE moved 2 mm: called drifted / not a remount  // unchanged checks above the chi-square(6) threshold (noise as known)
  double det_p_max = 0;    // largest p-value of a detected remount
  const double chi2_threshold = 6.0 * fQuantileUpper(0.01, 6, 1e5);
  std::vector<double> sim_s, wall_s, npose, upd_vs_recal, upd_vs_truth, old_vs_truth,
      recal_vs_truth, recal_sim_s;
  for (int run = 1; run <= runs; ++run) {
    sim::SimConfig c;
    c.seed = static_cast<std::uint64_t>(run);
    c.holder.remount_min_mm = c.holder.remount_max_mm = remount_mm;
    c.holder.remount_deg = remount_deg;
    sim::World w(c);
    CollectOptions opt;
    opt.applyStrategyPreset();
    opt.probe = w.localisingProbe();
    const std::string tag = std::to_string(run);
    Dataset parent_data_set;
    auto parent = calibrateWorld(w, opt, dir / ("cal" + tag + ".jsonl"), &parent_data_set);
    if (parent && std::getenv("AECAL_BENCH_NO_DIRECTIVITY_CORRECTION")) {
      PipelineOptions po;  // the calibration as recorded (docs/solvers.md "Directivity correction")
      po.correct_directivity = false;
      parent = calibrate(parent_data_set, po);
    }
    if (!parent || !parent->covariance_X) continue;
    const CheckPrior prior = checkPrior(*parent, parent_data ? &parent_data_set : nullptr,
                                        parent_data_set.probe);
    const CheckNumbers a = check(w, prior, opt, dir / ("check_same" + tag + ".jsonl"), poses);
    // The AE moved instead of the probe: the stored P 2 mm off, in a direction of this run.
    CheckPrior ae_moved = prior;
    ae_moved.P_base += 2.0 * Eigen::Vector3d(std::cos(run), std::sin(run), 0.5).normalized();
    const CheckNumbers m = check(w, ae_moved, opt, dir / ("check_ae" + tag + ".jsonl"), poses);
    ae_drifted += m.verdict == CheckVerdict::Drifted;
    ae_flagged += m.verdict == CheckVerdict::Drifted && m.rest_p < 0.01;
    w.remount();
    const Eigen::Isometry3d X_true = w.trueToolTImage();
    const CheckNumbers b = check(w, prior, opt, dir / ("check_moved" + tag + ".jsonl"), poses);
    const double r0 = w.nowS();
    const auto recal = calibrateWorld(w, opt, dir / ("recal" + tag + ".jsonl"), nullptr);
    ++ok_runs;
    fa += a.verdict == CheckVerdict::Drifted;
    fa_cannot += a.verdict == CheckVerdict::CannotTell;
    det += b.verdict == CheckVerdict::Drifted;
    det_cannot += b.verdict == CheckVerdict::CannotTell;
    fa_known_noise += a.statistic > chi2_threshold;
    rest_same += a.rest_p < 0.01;
    rest_moved += b.rest_p < 0.01;
    if (b.verdict == CheckVerdict::Drifted) det_p_max = std::max(det_p_max, b.p_value);
    for (const CheckNumbers* n : {&a, &b}) {
      sim_s.push_back(n->sim_s);
      wall_s.push_back(n->wall_s);
      npose.push_back(static_cast<double>(n->poses));
    }
    recal_sim_s.push_back(w.nowS() - r0);
    old_vs_truth.push_back(largestCornerMm(parent->tool_T_image, X_true, opt.probe));
    if (recal) recal_vs_truth.push_back(largestCornerMm(recal->tool_T_image, X_true, opt.probe));
    if (b.updated) {
      ++upd;
      upd_usable += b.updated_usable;
      upd_vs_truth.push_back(largestCornerMm(*b.updated, X_true, opt.probe));
      if (recal) upd_vs_recal.push_back(largestCornerMm(*b.updated, recal->tool_T_image, opt.probe));
    }
  }
  const auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  const auto mx = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  };
  fmt::print("bench_check: {} runs, remount {:g} mm / {:g} deg, poses {}, alpha 0.01, power 0.9, "
             "covariance {}\n",
             ok_runs, remount_mm, remount_deg, poses ? std::to_string(*poses) : "default",
             parent_data ? "joint (parent data set)" : "stored blocks");
  fmt::print("| quantity | value |\n| --- | --- |\n");
  fmt::print("| false alarms (unchanged probe called drifted) | {}/{} = {:.3f} |\n", fa, ok_runs,
             ok_runs ? double(fa) / ok_runs : 0.0);
  fmt::print("| unchanged probe: cannot tell | {}/{} |\n", fa_cannot, ok_runs);
  fmt::print("| unchanged probe above the chi-square(6) threshold {:.1f} (noise taken as known) | "
             "{}/{} |\n",
             chi2_threshold, fa_known_noise, ok_runs);
  fmt::print("| detections ({:g} mm / {:g} deg remount called drifted) | {}/{} = {:.3f} |\n",
             remount_mm, remount_deg, det, ok_runs, ok_runs ? double(det) / ok_runs : 0.0);
  fmt::print("| remounted probe: cannot tell | {}/{} |\n", det_cannot, ok_runs);
  fmt::print("| remounted probe: largest p-value of a detection | {:.2g} |\n", det_p_max);
  fmt::print("| 'a remount does not explain all of it' (p < 0.01): unchanged / remounted | {}/{} "
             "/ {}/{} |\n",
             rest_same, ok_runs, rest_moved, ok_runs);
  fmt::print("| AE moved 2 mm instead: called drifted / and 'a remount does not explain all of "
             "it' | {}/{} / {}/{} |\n",
             ae_drifted, ok_runs, ae_flagged, ok_runs);
  fmt::print("| poses per check: mean (max) | {:.1f} ({:.0f}) + the origin alignment |\n",
             mean(npose), mx(npose));
  fmt::print("| time per check: simulated mean (max) [s] | {:.1f} ({:.1f}) |\n", mean(sim_s),
             mx(sim_s));
  fmt::print("| time per check: wall mean (max) [s] | {:.3f} ({:.3f}) |\n", mean(wall_s),
             mx(wall_s));
  fmt::print("| full recalibration (quick): simulated mean [s] | {:.1f} |\n", mean(recal_sim_s));
  fmt::print("| updates written / usable by the gate | {} / {} |\n", upd, upd_usable);
  fmt::print("| updated X vs recalibration: largest corner, mean (max) [mm] | {:.3f} ({:.3f}) |\n",
             mean(upd_vs_recal), mx(upd_vs_recal));
  fmt::print("| updated X vs truth: largest corner, mean (max) [mm] | {:.3f} ({:.3f}) |\n",
             mean(upd_vs_truth), mx(upd_vs_truth));
  fmt::print("| recalibration vs truth: largest corner, mean (max) [mm] | {:.3f} ({:.3f}) |\n",
             mean(recal_vs_truth), mx(recal_vs_truth));
  fmt::print("| old X vs truth after the remount: largest corner, mean (max) [mm] | {:.3f} ({:.3f}) |\n",
             mean(old_vs_truth), mx(old_vs_truth));
  std::error_code ec;
  fs::remove_all(dir, ec);
  return 0;
}
