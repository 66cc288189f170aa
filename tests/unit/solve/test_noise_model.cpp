// The auto solver's noise model from the data, its coverage, the binomial outlier trigger, the
// scale test and the log-scale parameterisation (docs/solvers.md "Noise model", "Outliers",
// "Scale test").
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/core/localisation.hpp"
#include "aecal/core/ransac.hpp"
#include "aecal/core/uncertainty.hpp"
#include "aecal/solve/pipeline.hpp"
#include "aecal_test/predicted_spread.hpp"
#include "aecal_test/synthetic.hpp"
#include "helpers.hpp"

using namespace aecal;
using aecal::test::makeSynthetic;
using aecal::test::SyntheticOptions;

namespace {

Dataset noisy(int count, std::uint64_t seed, const NoiseSigmas& noise) {
  Dataset d = makeSynthetic({.count = count, .seed = seed});
  std::mt19937_64 rng(seed * 1000 + 17);
  aecal::test::addImageNoise(d, noise, rng, aecal::test::Elevational::InPoint);
  return d;
}

/// RMS true corner error / mean predicted corner sigma over `sets` data sets.
struct Coverage {
  double ratio = 0;
  int ransac_runs = 0, rejected = 0, estimated = 0;
};

Coverage coverage(int count, const NoiseSigmas& noise, int sets, const PipelineOptions& o = {}) {
  double ss = 0, sum_sigma = 0;
  Coverage c;
  for (int s = 1; s <= sets; ++s) {
    const Dataset d = noisy(count, static_cast<std::uint64_t>(s), noise);
    const CalibrationResult r = calibrate(d, o);
    REQUIRE(r.summary.converged);
    REQUIRE(r.corner_sigma_mm);
    const auto corners = d.probe.corners();
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d& ck = corners[static_cast<std::size_t>(k)];
      ss += (r.tool_T_image * ck - d.truth->tool_T_image * ck).squaredNorm();
      sum_sigma += (*r.corner_sigma_mm)[k];
    }
    for (const SolverSummary& st : r.stages) c.ransac_runs += st.solver == "ransac" ? 1 : 0;
    c.rejected += static_cast<int>(r.rejected.size());
    c.estimated += r.noise_model && r.noise_model->model == "estimated" ? 1 : 0;
  }
  c.ratio = std::sqrt(ss / (4.0 * sets)) / (sum_sigma / (4.0 * sets));
  return c;
}

}  // namespace

TEST_CASE("the per-axis noise is estimated from the residuals, whatever --sigma says",
          "[pipeline][noise]") {
  // 200 observations: 197 residual dof per axis. The variance-component estimate of a sigma
  // has relative sd 1/sqrt(2 dof) = 5 %; 4 sd = 20 % is the tolerance. The stated model
  // (default 0.1, 0.3, 0.05) is wrong on every axis, in different proportions.
  const NoiseSigmas truth{0.25, 0.08, 0.12};
  const Dataset d = noisy(200, 5, truth);
  const CalibrationResult r = calibrate(d);
  INFO(r.summary.message);
  REQUIRE(r.summary.converged);
  REQUIRE(r.noise_model);
  CHECK(r.noise_model->model == "estimated");
  CHECK(r.noise_model->resolved);  // the stated proportions were off by far more than 2x
  for (int k = 0; k < 3; ++k) {
    CHECK(r.noise_model->used_mm[k] == Approx(truth.vector()[k]).epsilon(0.20));
    CHECK(r.noise_model->dof[k] == Approx(200.0 - 3.0).margin(3.0));
  }
  CHECK(r.rejected.empty());
  // The covariance is the one of the estimate (not of the stated model): the first-order
  // spread at the solution with weights = truth = the estimate (aecal_test/predicted_spread,
  // written independently of the library), within the estimate's 20 % (the corner sigma is
  // linear in the sigmas).
  REQUIRE(r.corner_sigma_mm);
  const Eigen::Vector4d expected = aecal::test::predictedCornerSigmaMm(
      d.observations, r.tool_T_image, truth.vector(), truth.vector(), d.probe);
  for (int k = 0; k < 4; ++k) CHECK((*r.corner_sigma_mm)[k] == Approx(expected[k]).epsilon(0.2));

  // --noise stated keeps the stated sigmas; few observations do too, and say so.
  PipelineOptions stated;
  stated.noise = NoiseMode::Stated;
  const CalibrationResult s = calibrate(d, stated);
  REQUIRE(s.noise_model);
  CHECK(s.noise_model->model == "stated");
  const CalibrationResult few = calibrate(noisy(10, 6, truth));  // 10 - 3 = 7 dof < 8
  REQUIRE(few.noise_model);
  CHECK(few.noise_model->model == "stated");
  CHECK_THAT(few.noise_model->reason, Catch::Contains("rests on the stated sigmas"));
  const CalibrationResult enough = calibrate(noisy(11, 6, truth));  // 8 dof
  REQUIRE(enough.noise_model);
  CHECK(enough.noise_model->model == "estimated");
}

TEST_CASE("coverage: RMS true corner error over mean predicted sigma is 1 within its spread",
          "[pipeline][noise][coverage]") {
  // Sampling spread of the ratio over K data sets: per set the squared corner error is
  // ~ sigma_c^2 chi-square(d) / d with d >= 1 effective dof (1 when one direction dominates:
  // the worst case), so mean(err^2) has relative sd <= sqrt(2 / K) and the RMS (its square
  // root) <= sqrt(1 / (2K)); the mean predicted sigma varies far less (the estimated sigmas
  // average out over sets). K = 300: sd <= 4.1 %, and 3 sd = 12 % is the tolerance. The
  // estimated sigma is biased low by ~1/(4 dof) (Jensen: E sigma_hat < sigma): 2.3 % at
  // 14 observations, well inside it.
  const int K = 300;
  const double tol = 3.0 * std::sqrt(1.0 / (2.0 * K));
  SECTION("isotropic 0.1 mm noise, 14 observations (the default sigmas are wrong)") {
    const Coverage c = coverage(14, NoiseSigmas{0.1, 0.1, 0.1}, K);
    CHECK(c.estimated == K);
    CHECK(c.ratio == Approx(1.0).margin(tol));
  }
  SECTION("the default noise model, 50 observations") {
    const Coverage c = coverage(50, NoiseSigmas{}, K);
    CHECK(c.ratio == Approx(1.0).margin(tol));
  }
  SECTION("noise 3x the stated sigmas, 50 observations") {
    const Coverage c = coverage(50, NoiseSigmas{0.3, 0.9, 0.15}, K);
    CHECK(c.ratio == Approx(1.0).margin(tol));
  }
}

TEST_CASE("readings on the element and sample grids: no sigma below their rounding's spread",
          "[pipeline][noise]") {
  // A protocol revisits its AE positions. Here every true lateral position lies within 0.02 mm
  // of an element centre (x = pitch (ES - 64.5)) and every true depth within 0.005 mm of a
  // sample (z = DLY c / f_s), and p is that centre, as localise() reads it: the residuals are
  // the rounding errors, sd 0.02 / sqrt(3) = 0.0115 mm lateral and 0.0029 mm axial, while a
  // position anywhere on the grids (the next check's, the next collection's) rounds with sd
  // q / sqrt(12): 0.0857 mm (pitch 0.297 mm) and 0.0111 mm (0.0385 mm at 1540 m/s, 40 MHz).
  // The solve keeps both sigmas at those floors, exactly, and says so. The same data read off
  // the grids (p and the truth moved by a third of a step) are estimated as they are: a 37 dof
  // estimate is within 4 of its relative sd 1 / sqrt(2 dof) = 12 % (48 %) of the rounding's
  // sd, which keeps both below their floors (0.017 < 0.0857, 0.0043 < 0.0111 mm).
  const Dataset d = noisy(40, 8, NoiseSigmas{0.0, 0.03, 0.0});
  const Eigen::Isometry3d X = d.truth->tool_T_image;
  const double pitch = d.probe.pitchMm();
  const double sample = 1000.0 * d.probe.sos_m_per_s / d.probe.sampling_rate_hz;
  std::mt19937_64 rng(81);
  std::uniform_real_distribution<double> near_x(-0.02, 0.02), near_z(-0.005, 0.005);
  auto place = [&](Dataset data, double step_fraction) {
    for (Observation& o : data.observations) {
      const Eigen::Vector3d centre(
          pitch * (std::round(o.p_image.x() / pitch + 64.5) - 64.5 + step_fraction), 0.0,
          sample * (std::round(o.p_image.z() / sample) + step_fraction));
      const Eigen::Vector3d truth(centre.x() + near_x(rng), o.p_image.y(),
                                  centre.z() + near_z(rng));
      // Move the image so that the AE lies at `truth`: p moves by -t.
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      t.translation() = o.p_image - truth;
      o.base_T_tool = o.base_T_tool * X * t * X.inverse();
      o.p_image.x() = centre.x();
      o.p_image.z() = centre.z();
    }
    return data;
  };
  const CalibrationResult on = calibrate(place(d, 0.0));
  REQUIRE(on.noise_model);
  INFO(on.noise_model->reason);
  CHECK(on.noise_model->model == "estimated");
  CHECK(on.noise_model->used_mm.x() == Approx(pitch / std::sqrt(12.0)).epsilon(1e-12));
  CHECK(on.noise_model->used_mm.z() == Approx(sample / std::sqrt(12.0)).epsilon(1e-12));
  CHECK_THAT(on.noise_model->reason, Catch::Contains("element grid"));
  CHECK_THAT(on.noise_model->reason, Catch::Contains("sample grid"));
  CHECK(on.rejected.empty());

  const CalibrationResult off = calibrate(place(d, 1.0 / 3.0));
  REQUIRE(off.noise_model);
  INFO(off.noise_model->reason);
  CHECK(off.noise_model->used_mm.x() == Approx(0.02 / std::sqrt(3.0)).epsilon(0.48));
  CHECK(off.noise_model->used_mm.z() == Approx(0.005 / std::sqrt(3.0)).epsilon(0.48));
  CHECK_THAT(off.noise_model->reason, !Catch::Contains("grid"));
}

TEST_CASE("isotropic noise on 14 observations: RANSAC does not reject good points",
          "[pipeline][noise][outliers]") {
  // The case: isotropic 0.1 mm noise read with the default (0.1, 0.3, 0.05) made
  // axial residuals of 3 true sigma look like 6 and RANSAC rejected 2 of 14 good points. With
  // the per-axis sigmas from the data and the binomial trigger at alpha = 1e-3, RANSAC runs
  // on a clean set with probability ~alpha (the MAD-based sigmas from 11 dof are rough, so
  // allow 10 alpha): over 300 sets P(Bin(300, 0.01) >= 9) < 0.5 %, so at most 8 runs.
  int runs = 0, rejected = 0;
  for (int s = 1; s <= 300; ++s) {
    const CalibrationResult r =
        calibrate(noisy(14, static_cast<std::uint64_t>(s), NoiseSigmas{0.1, 0.1, 0.1}));
    for (const SolverSummary& st : r.stages) runs += st.solver == "ransac" ? 1 : 0;
    rejected += static_cast<int>(r.rejected.size());
  }
  CHECK(runs <= 8);
  CHECK(rejected <= 8);
}

TEST_CASE("the outlier trigger is a binomial tail: it asks how many residuals are large at n",
          "[pipeline][outliers]") {
  // Exact values: Q(4.0331) = 1e-3 (chi_3 99.9 %); the binomial tail against a direct sum.
  CHECK(chi3Survival(kChi3Sigma999) == Approx(1e-3).epsilon(1e-3));
  CHECK(chi3Survival(0.0) == 1.0);
  {
    const int n = 30, j = 4;
    const double p = 0.02;
    double direct = 0;
    for (int m = j; m <= n; ++m) {
      direct += std::exp(std::lgamma(n + 1.0) - std::lgamma(m + 1.0) - std::lgamma(n - m + 1.0)) *
                std::pow(p, m) * std::pow(1 - p, n - m);
    }
    CHECK(binomialUpperTail(30, 4, p) == Approx(direct).epsilon(1e-10));
  }
  // Clean chi_3 norms at 10^5: ~100 exceed 4.03 sigma by chance; that is not evidence.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  std::vector<double> e(100000);
  for (double& v : e) {
    const double a = n01(rng), b = n01(rng), c = n01(rng);
    v = std::sqrt(a * a + b * b + c * c);
  }
  const auto over = std::count_if(e.begin(), e.end(), [](double v) { return v > kChi3Sigma999; });
  CHECK(over > 50);  // Poisson(100): 50 is 5 sd below
  CHECK_FALSE(outlierEvidence(e, 1e-3).suspected);
  // One gross residual at 10^5 is (7 sigma: Q = 1.2e-10, tail 1.2e-5); one of 5.5 is not.
  e[17] = 7.0;
  CHECK(outlierEvidence(e, 1e-3).suspected);
  e[17] = 5.5;
  CHECK_FALSE(outlierEvidence(e, 1e-3).suspected);
  // At n = 14 one residual of 4.8 sigma is (14 Q(4.8) = 5.4e-4), one of 4.5 is not (2e-3);
  // the other 13 at 1.5 sigma (each reached with p = 0.52) are the bulk, not evidence.
  std::vector<double> small(14, 1.5);
  small[3] = 4.8;
  CHECK(outlierEvidence(small, 1e-3).suspected);
  small[3] = 4.5;
  CHECK_FALSE(outlierEvidence(small, 1e-3).suspected);
}

TEST_CASE("auto on 10^5 clean observations runs no RANSAC and rejects nothing",
          "[pipeline][outliers]") {
  const Dataset d = noisy(100000, 11, NoiseSigmas{});
  const CalibrationResult r = calibrate(d);
  INFO(r.summary.message);
  REQUIRE(r.summary.converged);
  for (const SolverSummary& st : r.stages) CHECK(st.solver != "ransac");
  CHECK(r.rejected.empty());
}

TEST_CASE("the default solve tests the scales against 1 and catches a wrong speed of sound",
          "[pipeline][scale]") {
  // Localised with 1540 m/s in 20 C water (1482.4 m/s): every z is 3.9 % too large. The
  // data set's probe says 1540 (the SOS used), so the implied SOS is 1540 x axial scale.
  const double water = waterSpeedOfSoundMPerS(20.0);
  Dataset d = noisy(40, 21, NoiseSigmas{});
  for (Observation& o : d.observations) o.p_image.z() *= 1540.0 / water;
  const CalibrationResult r = calibrate(d);
  INFO(r.summary.message);
  REQUIRE(r.summary.converged);
  REQUIRE(r.scale_test);
  CHECK(r.scale_test->tested);
  CHECK(r.scale_test->significant);
  CHECK(r.scale_test->z[1] < -10);
  CHECK_THAT(r.scale_test->message, Catch::Contains("1540 m/s, looks wrong"));
  // The one-step estimate is within 3 sigma of the truth (its own sigma, plus the one-step
  // linearisation error, second order in a 4 % change).
  CHECK(std::abs(r.scale_test->scale[1] - water / 1540.0) < 3.0 * r.scale_test->sigma[1] + 0.002);
  CHECK(std::abs(r.scale_test->implied_sos_m_per_s - water) < 5.0);
  // ... then estimated: X as good as with --scale.
  CHECK(r.scale_estimated);
  CHECK(r.scale.y() == Approx(water / 1540.0).margin(0.003));
  REQUIRE(r.corner_sigma_mm);
  CHECK(aecal::test::maxCornerErrorMm(r.tool_T_image, d.truth->tool_T_image) <
        4.0 * r.corner_sigma_mm->maxCoeff());

  // Without the SOS error the test runs and does not fire (p >= 1e-3 in 99.9 % of data sets;
  // this seed's statistic is printed on failure).
  const CalibrationResult ok = calibrate(noisy(40, 21, NoiseSigmas{}));
  REQUIRE(ok.scale_test);
  INFO(ok.scale_test->message);
  CHECK(ok.scale_test->tested);
  CHECK_FALSE(ok.scale_test->significant);
  CHECK_FALSE(ok.scale_estimated);
}

TEST_CASE("the scale test fires at its level on clean data", "[pipeline][scale]") {
  // Under scale = 1 the score statistic is chi-square(2): P(S > chi2_2(0.9)) = 10 %. With the
  // estimated noise model and 40 observations, over 400 sets the count above 4.605 is
  // Bin(400, 0.1): mean 40, sd 6; 4 sd either way.
  int above = 0;
  for (int s = 1; s <= 400; ++s) {
    const CalibrationResult r =
        calibrate(noisy(40, static_cast<std::uint64_t>(s) + 500, NoiseSigmas{}));
    REQUIRE(r.scale_test);
    above += r.scale_test->statistic > 4.605 ? 1 : 0;
  }
  CHECK(above >= 40 - 24);
  CHECK(above <= 40 + 24);
}

TEST_CASE("the estimated scale stays positive: log-scale parameterisation", "[pipeline][scale]") {
  // A start with a negative scale (what an additive step could reach on poor data) is turned
  // positive, and the refinement can only multiply it by exp(step).
  const Dataset d = noisy(30, 31, NoiseSigmas{});
  CalibrationResult start = calibrate(d);
  start.scale = Eigen::Vector2d(-0.7, 0.0);
  RefineOptions ro;
  ro.estimate_scale = true;
  const CalibrationResult r = refine(d.observations, start, ro);
  CHECK(r.scale.minCoeff() > 0);
  CHECK(r.summary.converged);
  CHECK(r.scale.x() == Approx(1.0).margin(0.01));
  // Poor pixel data (RMS residual ~6 mm, spacings 4-7x apart, the case) with
  // --outliers ransac: every seed writes positive spacings.
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    Dataset px = makeSynthetic({.count = 20, .seed = seed});
    px.unit = PointUnit::Pixel;
    std::mt19937_64 rng(seed);
    aecal::test::addImageNoise(px, NoiseSigmas{6.0, 6.0, 6.0}, rng);
    for (Observation& o : px.observations) {
      o.p_image.x() /= 0.3;
      o.p_image.z() /= 0.05;
    }
    PipelineOptions o;
    o.outliers = OutlierPolicy::Always;
    const CalibrationResult pr = calibrate(px, o);
    if (pr.summary.converged) CHECK(pr.scale.minCoeff() > 0);
  }
}
