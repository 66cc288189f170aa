// aecal check's library (collect/check.hpp; docs/collect.md "Rechecking a calibration"): the F
// distribution it tests with, the teach it plans from, and on the simulator its false-alarm
// rate, its detection rate of a 1 mm / 1 deg remount, the update's error, and a paused check
// resumed to its verdict.
#include <atomic>
#include <cmath>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "aecal/collect/check.hpp"
#include "aecal/collect/session.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/core/uncertainty.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return aecal::test::scratchFile("check", name); }

double normalSurvival(double x) { return 0.5 * std::erfc(x / std::sqrt(2.0)); }

/// A quick-protocol calibration of `w` and its check prior.
struct Calibrated {
  CalibrationResult result;
  CheckPrior prior;
};
Calibrated calibrate(sim::World& w, const std::string& name) {
  const fs::path j = scratch(name);
  fs::remove(j);
  Session s = Session::start(j, {w.robot(), w.ae(), w.clock()}, quickProtocol(), w.teach(),
                             aecal::test::optionsFor(w), nlohmann::json::object());
  const SessionResult r = s.run();
  REQUIRE(r.result);
  return {*r.result, checkPrior(*r.result, &r.dataset)};
}

CheckRun check(sim::World& w, const CheckPrior& prior, const std::string& name) {
  const fs::path j = scratch(name);
  fs::remove(j);
  const CheckPlan plan = planCheck(prior, w.teach(), CheckOptions{});
  Session s = Session::start(j, {w.robot(), w.ae(), w.clock()}, plan.protocol, plan.teach,
                             checkCollectOptions(aecal::test::optionsFor(w)),
                             nlohmann::json::object());
  CheckRun r = runCheck(s, prior, CheckOptions{}, GateCriteria{});
  REQUIRE(r.outcome);
  return r;
}

}  // namespace

TEST_CASE("The F quantiles and the noncentral power agree with published values",
          "[check][stats]") {
  // Upper points of F from the standard tables (e.g. NIST/SEMATECH e-Handbook 1.3.6.7.2).
  CHECK(fQuantileUpper(0.05, 5, 10) == Approx(3.326).epsilon(1e-3));
  CHECK(fQuantileUpper(0.01, 6, 30) == Approx(3.473).epsilon(1e-3));
  CHECK(fSurvival(3.326, 5, 10) == Approx(0.05).epsilon(2e-3));
  // Noncentral chi-square(1, lambda) in closed form: P(|Z + sqrt(lambda)| > sqrt(c)); F with
  // 10^5 denominator dof is that to O(1/dof) = 1e-5 relative in the quantile.
  const double c = 6.6349, lambda = 9.0;
  const double exact =
      normalSurvival(std::sqrt(c) - std::sqrt(lambda)) + normalSurvival(std::sqrt(c) + std::sqrt(lambda));
  CHECK(noncentralFSurvival(c, 1, 1e5, lambda) == Approx(exact).epsilon(1e-3));
  CHECK(noncentralFSurvival(c, 1, 1e5, 0.0) == Approx(0.01).epsilon(2e-3));
}

TEST_CASE("A check plans with the stored X exactly, and more poses never lower the power",
          "[check][plan]") {
  sim::World w;
  const Calibrated c = calibrate(w, "plan.jsonl");
  const CheckPlan plan = planCheck(c.prior, w.teach(), CheckOptions{});
  const Eigen::Isometry3d X = estimateFromTeach(plan.teach).tool_T_image;
  CHECK((X.matrix() - c.result.tool_T_image.matrix()).norm() < 1e-9);
  CHECK(plan.protocol.targets.size() == plan.poses);
  CHECK(plan.power_reached);
  double last = 0;
  for (std::size_t n = 1; n <= 14; ++n) {
    const double p = planCheck(c.prior, w.teach(), CheckOptions{}, n).predicted_power;
    CHECK(p >= last - 1e-9);
    last = p;
  }
  CHECK(c.prior.joint);
  // The joint covariance is the fit's (J^T W J)^-1 with the sigmas the stored covariance
  // assumes, plus the stored covariance's excess over it (the mid-plane systematic of a
  // searched collection, docs/solvers.md, which no information matrix of the residuals
  // holds): its X block is the stored covariance_X where that is larger, and differs from it
  // elsewhere only by the weights' error of the sandwich (docs/solvers.md "Noise model": at
  // most ~6 % for weights within 2x): 10 % at the corners.
  const Eigen::Matrix<double, 6, 6> joint_X = c.prior.covariance.topLeftCorner<6, 6>();
  const Eigen::Vector4d joint_sigma = cornerSigmaMm(c.result.tool_T_image, joint_X, c.prior.probe);
  for (int k = 0; k < 4; ++k) CHECK(joint_sigma[k] == Approx((*c.result.corner_sigma_mm)[k]).epsilon(0.10));
}

TEST_CASE("On the simulator a check keeps its false-alarm rate, detects a 1 mm and 1 deg remount "
          "and updates X to the truth",
          "[check][sim]") {
  // 30 runs: 0.4 CPU-s, 7 s wall (the journals' fsyncs). alpha = 0.01: false alarms ~
  // Bin(30, 0.01); P(>= 3) = 0.0033, so at most 2 fails a correct test 1 time in 300. The pose
  // count is chosen for power >= 0.9 against the least detectable remount of 1 mm (corner RMS);
  // a 1 mm + 1 deg remount moves the corners by more, so detections ~ Bin(30, p >= 0.9):
  // P(<= 22 | 0.9) = 0.008, so >= 23.
  const int runs = 30;
  int false_alarms = 0, detections = 0, no_update = 0;
  for (int k = 1; k <= runs; ++k) {
    sim::SimConfig cfg;
    cfg.seed = 500 + static_cast<std::uint64_t>(k);
    cfg.holder.remount_min_mm = cfg.holder.remount_max_mm = 1.0;
    cfg.holder.remount_deg = 1.0;
    sim::World w(cfg);
    const Calibrated c = calibrate(w, "rate_cal.jsonl");
    const CheckRun same = check(w, c.prior, "rate_same.jsonl");
    false_alarms += same.outcome->verdict == CheckVerdict::Drifted;
    w.remount();
    const CheckRun moved = check(w, c.prior, "rate_moved.jsonl");
    INFO("seed " << cfg.seed << ": " << moved.outcome->message);
    if (moved.outcome->verdict != CheckVerdict::Drifted) continue;
    ++detections;
    if (!moved.outcome->updated) {  // the rest test's own false alarm: "not a remount"
      ++no_update;
      continue;
    }
    const CalibrationResult& u = *moved.outcome->updated;
    const TruthErrors e = compareToTruth(u.tool_T_image, w.trueToolTImage(), c.prior.probe);
    const TruthErrors old = compareToTruth(c.result.tool_T_image, w.trueToolTImage(), c.prior.probe);
    // Each corner within 4 of its predicted 1-sigma (the norm of a 3-D Gaussian error beyond 4
    // times sqrt(trace) is rarer than 1e-3), and always closer than the stale X.
    for (int i = 0; i < 4; ++i) CHECK(e.corner_mm[i] < 4.0 * (*u.corner_sigma_mm)[i]);
    CHECK(e.corner_mm.maxCoeff() < old.corner_mm.maxCoeff());
    CHECK(applyGate(u).usable());
  }
  CHECK(false_alarms <= 2);
  CHECK(detections >= 23);
  // A true remount refused an update by the rest test: alpha 0.01 by design, 12/600 = 2 %
  // measured (bench_check, quick collections directivity-corrected; 6/600 with the lateral
  // resolution floor alone, 15/600 before it); Bin(30, 0.02): P(>= 4) = 0.003, so at most 3.
  CHECK(no_update <= 3);
}

TEST_CASE("A check paused half way resumes from its journal to a verdict on every pose",
          "[check][resume]") {
  sim::World w(aecal::test::seededSimConfig(7));
  const Calibrated c = calibrate(w, "resume_cal.jsonl");
  w.remount();
  const CheckPlan plan = planCheck(c.prior, w.teach(), CheckOptions{}, 4);
  const fs::path j = scratch("resume_check.jsonl");
  fs::remove(j);
  const CollectOptions opt = checkCollectOptions(aecal::test::optionsFor(w));
  std::atomic<bool> stop{false};
  {
    Session s = Session::start(j, {w.robot(), w.ae(), w.clock()}, plan.protocol, plan.teach, opt,
                               nlohmann::json::object());
    const CheckRun r = runCheck(s, c.prior, CheckOptions{}, GateCriteria{}, &stop,
                                [&](const Progress& p) {
                                  if (p.recorded >= 2) stop = true;
                                });
    REQUIRE(r.session.report.status == Status::Interrupted);
    CHECK_FALSE(r.outcome);
  }
  Session s = Session::resume(j, readJournal(j), {w.robot(), w.ae(), w.clock()}, opt);
  const CheckRun r = runCheck(s, c.prior, CheckOptions{}, GateCriteria{});
  REQUIRE(r.outcome);
  CHECK(r.observations.size() == 1 + plan.poses);  // the origin and every target, none twice
  CHECK(r.outcome->verdict == CheckVerdict::Drifted);
  // The check's data set keeps the robot's reports as a collection's does, the origin's and
  // those recorded before the pause included (docs/formats.md "Reported poses").
  for (const Observation& o : r.observations) CHECK(o.reported_base_T_tool.has_value());
}

TEST_CASE("A moved AE is called drifted but not taken for a remount, and nothing is updated",
          "[check][ae-moved]") {
  // The stored P 2 mm off is what a check sees when the AE moved and the probe did not. At the
  // check's +-20 deg poses a base-frame shift of P is a different image-frame shift at every
  // pose (by up to 2 mm x 2 sin 10 deg = 0.7 mm, many sigmas of 0.05-0.08 mm), which no rigid
  // change of X reproduces: the rest of the residuals is then far beyond alpha (bench_check:
  // 40 of 40 runs).
  sim::World w(aecal::test::seededSimConfig(11));
  Calibrated c = calibrate(w, "ae_cal.jsonl");
  c.prior.P_base += Eigen::Vector3d(2.0, 0.0, 0.0);
  const CheckRun r = check(w, c.prior, "ae_check.jsonl");
  CHECK(r.outcome->verdict == CheckVerdict::Drifted);
  CHECK(r.outcome->test.rest_p_value < 1e-6);
  CHECK_FALSE(r.outcome->updated);
  CHECK(r.outcome->message.find("the AE or the tank has moved") != std::string::npos);
  CHECK(r.outcome->message.find("by image axis lateral") != std::string::npos);
}

TEST_CASE("The rest of a check splits by image axis: a lateral scale error shows as lateral",
          "[check][rest]") {
  // rest_by_axis adds up to the rest statistic (e^T C^-1 e = omnibus - T for the fitted
  // remount: exact up to rounding, 1e-9 relative). Read with a 5 % lateral scale error (a wrong
  // aperture), the unchanged probe's check points move by 5 % of x: 0.4-0.5 mm at the check's
  // |x| of 8-10 mm, 4.7-5.8 lateral sigmas (0.0857 mm) each and of opposite signs across the
  // image, which no rigid remount reproduces: squared, 22-34 per tilted pose, more than 100
  // over the six even after a remount fit takes its best share. The other two axes get the
  // remount fit's leak and their own noise, about their component count (2 x 7 = 14) without
  // the leak: the lateral axis must carry most of the rest.
  sim::World w(aecal::test::seededSimConfig(12));
  const Calibrated c = calibrate(w, "axis_cal.jsonl");
  const CheckRun same = check(w, c.prior, "axis_check.jsonl");
  REQUIRE(same.outcome);
  const CheckTest& t0 = same.outcome->test;
  REQUIRE(t0.k == 6);
  CHECK(t0.rest_by_axis.sum() == Approx(t0.rest_statistic).epsilon(1e-9));
  std::vector<Observation> scaled = same.observations;
  for (Observation& o : scaled) o.p_image.x() *= 1.05;
  const CheckTest t = testObservations(scaled, c.prior, CheckOptions{});
  INFO("rest by axis " << t.rest_by_axis.transpose() << ", rest " << t.rest_statistic);
  CHECK(t.rest_by_axis.sum() == Approx(t.rest_statistic).epsilon(1e-9));
  CHECK(t.rest_by_axis.x() > 100.0);
  CHECK(t.rest_by_axis.x() > 0.5 * t.rest_statistic);
}
