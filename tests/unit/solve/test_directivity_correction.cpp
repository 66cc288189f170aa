// The directivity correction of the auto solver (docs/solvers.md "Directivity correction"):
// an AE less sensitive off its axis puts each TC peak off the geometric mid-plane, by an
// amount the TC profiles themselves predict. Here the data are made so: every observation's
// AE truly sits at the y the paper's directivity gives its tilt, and its profile (recorded on
// its TC peak) has the peak TC that directivity gives.
#include <algorithm>
#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include "aecal/core/directivity.hpp"
#include "aecal/core/observability.hpp"
#include "aecal/solve/pipeline.hpp"
#include "aecal_test/synthetic.hpp"

using namespace aecal;

namespace {

// The simulator's AE (docs/simulator.md): S(theta) = 1 - 0.7 (theta / 40 deg)^2.
const double kTrueA = 0.7 / std::pow(40.0 * M_PI / 180.0, 2);  // 1.436 /rad^2
constexpr double kBeamSigmaMm = 1.2;
constexpr double kPeakTc = 100.0;
constexpr double kAmplitudeNoise = 0.03;  // relative, 1 sigma, on each profile's peak TC

/// The generator's 50 poses, tilted up to 0.4 rad (23 deg) about each image axis, with the
/// AE's lateral and axial noise (0.1, 0.05 mm); the elevational error is what each test puts
/// there.
test::SyntheticOptions tiltedPoses(std::uint64_t seed) {
  test::SyntheticOptions so;
  so.seed = seed;
  so.max_angle_rad = 0.4;
  so.sigma_lateral_mm = 0.1;
  so.sigma_axial_mm = 0.05;
  return so;
}

/// A profile recorded on its TC peak: a Gaussian of width kBeamSigmaMm and peak `peak`,
/// sampled every 0.3 mm over +-3 mm, in whole counts.
std::vector<TcSample> centredProfile(double peak) {
  std::vector<TcSample> p;
  for (int k = -10; k <= 10; ++k) {
    const double s = 0.3 * k;
    const double tc = peak * std::exp(-s * s / (2.0 * kBeamSigmaMm * kBeamSigmaMm));
    p.push_back(TcSample{s, static_cast<int>(std::lround(tc))});
  }
  return p;
}

struct Made {
  Dataset data;
  double largest_shift_mm = 0;
};

/// tiltedPoses (tilted from the nominal image orientation R0 of the generator) moved so that the AE sits at y = 2 a sigma_b^2 theta_x /
/// (z S(theta)) in the image, theta measured from R0, each with a TC profile centred on the
/// recorded pose.
Made makeDirectional(std::uint64_t seed) {
  Made m;
  m.data = test::makeSynthetic(tiltedPoses(seed));
  const Eigen::Isometry3d X = m.data.truth->tool_T_image;
  Eigen::Matrix3d R0;
  R0 << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  std::mt19937_64 rng(seed + 1000);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (Observation& ob : m.data.observations) {
    const Eigen::Matrix3d R_img = ob.base_T_tool.linear() * X.linear();
    const Eigen::AngleAxisd d(R0.transpose() * R_img);
    const Eigen::Vector3d tilt = d.angle() * d.axis();
    const double S = 1.0 - kTrueA * tilt.head<2>().squaredNorm();
    const double y = 2.0 * kTrueA * kBeamSigmaMm * kBeamSigmaMm * tilt.x() / (ob.p_image.z() * S);
    m.largest_shift_mm = std::max(m.largest_shift_mm, std::abs(y));
    // The AE at image y: the probe moved by -y along image y (P is fixed in the base).
    ob.base_T_tool.pretranslate(-(R_img * Eigen::Vector3d(0.0, y, 0.0)));
    ob.tc_profile = centredProfile(kPeakTc * S * (1.0 + kAmplitudeNoise * n01(rng)));
  }
  return m;
}

double largestCornerError(const CalibrationResult& r, const Dataset& d) {
  double e = 0;
  for (const Eigen::Vector3d& c : d.probe.corners())
    e = std::max(e, (r.tool_T_image * c - d.truth->tool_T_image * c).norm());
  return e;
}

}  // namespace

TEST_CASE("the directivity correction finds the AE off the image plane where its TC peaks",
          "[pipeline][noise][midplane][directivity]") {
  const Made m = makeDirectional(21);
  PipelineOptions off;
  off.correct_directivity = false;
  const CalibrationResult with = calibrate(m.data), without = calibrate(m.data, off);
  REQUIRE(with.summary.converged);
  REQUIRE(without.summary.converged);
  REQUIRE(with.corner_sigma_mm);
  INFO(with.summary.message);
  CHECK_THAT(with.summary.message, Catch::Contains("directivity correction (S = 1 - a theta^2"));
  CHECK_THAT(without.summary.message, !Catch::Contains("directivity correction ("));
  CHECK_THAT(with.noise_model->reason, Catch::Contains("the directivity correction's uncertainty"));

  // The curvature from the 50 peak TCs: 3 % amplitude noise on peaks of 100 S counts over a
  // spread of theta^2 up to 0.32 rad^2 gives a standard error of about 0.05 /rad^2; the printed
  // sigma is the fit's own, and a is within 3 of it.
  const std::string& msg = with.summary.message;
  const auto at = msg.find("a = ");
  REQUIRE(at != std::string::npos);
  const double a = std::stod(msg.substr(at + 4));
  const auto sat = msg.find("sigma ", at);
  const double a_sigma = std::stod(msg.substr(sat + 6));
  CHECK(a_sigma > 0);
  CHECK(a_sigma < 0.2);
  CHECK(std::abs(a - kTrueA) <= 3.0 * a_sigma + 0.01);  // + the 2-decimal print

  // X: uncorrected, the shifts (up to ~0.2 mm, linear in the tilt about image x) are an axial
  // translation of X well beyond its random error; corrected, what is left is the image noise
  // and the fitted axis's error: the corner error is within 3 predicted sigma.
  const double e_with = largestCornerError(with, m.data);
  const double e_without = largestCornerError(without, m.data);
  const double sigma = std::max({(*with.corner_sigma_mm)[0], (*with.corner_sigma_mm)[1],
                                 (*with.corner_sigma_mm)[2], (*with.corner_sigma_mm)[3]});
  INFO("largest shift " << m.largest_shift_mm << " mm; corner error with " << e_with
                        << ", without " << e_without << ", predicted sigma " << sigma);
  CHECK(m.largest_shift_mm > 0.1);
  CHECK(e_with <= 3.0 * sigma);
  CHECK(e_with < 0.5 * e_without);
}

TEST_CASE("no directivity correction where the peak TCs show no directivity",
          "[pipeline][noise][midplane][directivity]") {
  // Profiles of one peak TC whatever the tilt: a = 0 is not above twice its standard error,
  // so the data stay as recorded and the solve is the one without the correction.
  Dataset d = test::makeSynthetic(tiltedPoses(22));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (Observation& ob : d.observations)
    ob.tc_profile = centredProfile(kPeakTc * (1.0 + kAmplitudeNoise * n01(rng)));
  PipelineOptions off;
  off.correct_directivity = false;
  const CalibrationResult with = calibrate(d), without = calibrate(d, off);
  REQUIRE(with.summary.converged);
  CHECK_THAT(with.summary.message, !Catch::Contains("directivity correction ("));
  CHECK((with.tool_T_image.matrix() - without.tool_T_image.matrix()).norm() < 1e-12);
}

TEST_CASE("the directivity fit compares peak TCs read at one board setting only",
          "[pipeline][noise][midplane][directivity][sensitivity]") {
  // The 15 most tilted observations read at a board setting with twice the gain (the
  // simulator's 14 against its 10, docs/simulator.md), their peak TCs doubled: peaks that grow
  // with the tilt. Fitted with the others they hide the directivity; the fit keeps the 35 read
  // at the common setting, and a comes out as from those alone.
  Made m = makeDirectional(23);
  const Eigen::Matrix3d R = m.data.truth->tool_T_image.linear();
  std::vector<Observation>& obs = m.data.observations;
  const Eigen::Matrix3d R_mean = meanImageRotation(obs, R);
  std::vector<std::pair<double, std::size_t>> by_tilt;
  for (std::size_t i = 0; i < obs.size(); ++i)
    by_tilt.emplace_back(imageRotationFrom(obs[i], R, R_mean).head<2>().norm(), i);
  std::sort(by_tilt.rbegin(), by_tilt.rend());
  for (std::size_t k = 0; k < obs.size(); ++k) {
    Observation& ob = obs[by_tilt[k].second];
    const bool bright = k < 15;
    ob.ae_sensitivity = bright ? 14.0 : 10.0;
    if (bright)
      for (TcSample& t : ob.tc_profile) t.tc *= 2;
  }
  const auto fitted = estimateDirectivity(obs, R);
  REQUIRE(fitted);
  CHECK(fitted->profiles == 35);
  INFO("a " << fitted->a << " +- " << fitted->a_sigma << ", true " << kTrueA);
  // 3 % amplitude noise on 35 peaks: a's standard error is the fit's own (delta method).
  CHECK(std::abs(fitted->a - kTrueA) <= 3.0 * fitted->a_sigma);

  // The same TCs with no setting recorded compare as one: the doubled peaks spoil the fit.
  for (Observation& ob : obs) ob.ae_sensitivity.reset();
  const auto mixed = estimateDirectivity(obs, R);
  CHECK((!mixed || std::abs(mixed->a - kTrueA) > 3.0 * mixed->a_sigma));
}
