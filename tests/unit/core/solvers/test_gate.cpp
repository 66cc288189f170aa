// The quality gate (aecal/core/gate.hpp; docs/solvers.md "The quality gate") on hand-built
// results whose sigmas are worked out in the comments, on both sides of every bound.
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "aecal/core/gate.hpp"

namespace {

using aecal::applyGate;
using aecal::CalibrationResult;
using aecal::GateLevel;

constexpr double kPi = 3.14159265358979323846;

/// Converged and observable, with corner sigmas `worst` (and smaller ones) and an isotropic
/// rotation 1-sigma of `rot_rad` [rad] on the covariance's omega block.
CalibrationResult solved(double worst, double rot_rad) {
  CalibrationResult r;
  r.observability.observable = true;
  r.observability.verdict = "observable";
  r.summary.converged = true;
  r.summary.termination = "converged";
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  C.diagonal() << 0.01, 0.01, 0.01, rot_rad * rot_rad, rot_rad * rot_rad, rot_rad * rot_rad;
  r.covariance_X = C;
  r.corner_sigma_mm = Eigen::Vector4d(0.5 * worst, worst, 0.25 * worst, 0.75 * worst);
  return r;
}

bool mentions(const aecal::GateVerdict& v, const std::string& what) {
  if (v.headline.find(what) != std::string::npos) return true;
  for (const std::string& s : v.reasons) {
    if (s.find(what) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("gate: the rotation sigma is the largest eigenvalue's root, in degrees") {
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  // omega block [[4, 3, 0], [3, 4, 0], [0, 0, 1]] e-6 rad^2: eigenvalues 7, 1, 1 (e-6), so the
  // largest rotation sigma is sqrt(7e-6) rad = 2.64575e-3 rad = 0.1515904 deg.
  C(3, 3) = C(4, 4) = 4e-6;
  C(3, 4) = C(4, 3) = 3e-6;
  C(5, 5) = 1e-6;
  C(0, 0) = 100.0;  // translation variance does not enter
  CHECK(aecal::rotationSigmaDeg(C) == Approx(0.1515904).epsilon(1e-6));
}

TEST_CASE("gate: green within half of both bounds, amber above half, red above the bound") {
  // Default bounds 0.8 mm and 1.5 deg; 0.002 rad = 0.1146 deg is below half of 1.5 deg.
  const auto green = applyGate(solved(0.39, 0.002));
  CHECK(green.level == GateLevel::Usable);
  CHECK(green.usable());
  CHECK(green.worst_corner_sigma_mm == 0.39);
  CHECK(green.rotation_sigma_deg == Approx(0.002 * 180 / kPi).epsilon(1e-12));
  CHECK(green.headline.rfind("Usable: worst corner sigma 0.39 mm (bound 0.8)", 0) == 0);

  const auto amber = applyGate(solved(0.41, 0.002));  // 0.41 > 0.4 = half of 0.8
  CHECK(amber.level == GateLevel::Marginal);
  CHECK(amber.usable());
  CHECK(mentions(amber, "the worst corner sigma is above half its bound"));

  const auto edge = applyGate(solved(0.8, 0.002));  // the bound itself passes
  CHECK(edge.level == GateLevel::Marginal);

  const auto red = applyGate(solved(0.81, 0.002));
  CHECK(red.level == GateLevel::NotUsable);
  CHECK_FALSE(red.usable());
  CHECK(red.headline.rfind("NOT USABLE: worst corner sigma 0.81 mm is above the bound 0.8 mm",
                           0) == 0);
}

TEST_CASE("gate: the rotation bound decides on its own") {
  // 0.0261 rad = 1.4954 deg passes 1.5 deg (amber: above 0.75); 0.0263 rad = 1.5069 deg fails.
  CHECK(applyGate(solved(0.1, 0.0261)).level == GateLevel::Marginal);
  const auto red = applyGate(solved(0.1, 0.0263));
  CHECK(red.level == GateLevel::NotUsable);
  CHECK(mentions(red, "rotation sigma 1.51 deg is above the bound 1.5 deg"));
}

TEST_CASE("gate: the bounds stored with the result are the ones applied") {
  CalibrationResult r = solved(0.35, 0.002);
  CHECK(applyGate(r).level == GateLevel::Usable);
  r.gate.max_corner_sigma_mm = 0.3;
  const auto v = applyGate(r);
  CHECK(v.level == GateLevel::NotUsable);
  CHECK(v.criteria.max_corner_sigma_mm == 0.3);
  CHECK(mentions(v, "above the bound 0.3 mm"));
  r.gate.max_corner_sigma_mm = 2.0;  // 0.35 <= 1.0 = half of 2.0: green again
  CHECK(applyGate(r).level == GateLevel::Usable);
}

TEST_CASE("gate: unobservable, not converged and no covariance are red") {
  CalibrationResult r = solved(0.1, 0.001);
  r.observability.observable = false;
  r.observability.verdict = "translations only";
  CHECK(applyGate(r).level == GateLevel::NotUsable);
  CHECK(mentions(applyGate(r), "translations only"));

  r = solved(0.1, 0.001);
  r.summary.converged = false;
  r.summary.termination = "max iterations";
  CHECK(applyGate(r).level == GateLevel::NotUsable);
  CHECK(mentions(applyGate(r), "did not converge (max iterations)"));

  r = solved(0.1, 0.001);
  r.covariance_X.reset();
  r.corner_sigma_mm.reset();
  const auto v = applyGate(r);
  CHECK(v.level == GateLevel::NotUsable);
  CHECK(std::isnan(v.worst_corner_sigma_mm));
  CHECK(mentions(v, "no covariance"));
}

TEST_CASE("gate: implausible or non-positive scales are red, plausible ones pass") {
  CalibrationResult r = solved(0.1, 0.001);
  r.scale_estimated = true;
  r.scale = Eigen::Vector2d(0.10, 0.19);  // 1.9x apart: within the default 2x
  CHECK(applyGate(r).level == GateLevel::Usable);
  r.scale = Eigen::Vector2d(0.10, 0.45);  // 4.5x apart
  CHECK(applyGate(r).level == GateLevel::NotUsable);
  CHECK(mentions(applyGate(r), "differ 4.5x"));
  r.scale = Eigen::Vector2d(-0.10, 0.10);
  CHECK(applyGate(r).level == GateLevel::NotUsable);
  CHECK(mentions(applyGate(r), "lateral scale -0.1 is not a positive number"));
  r.scale_estimated = false;  // a scale that was not estimated is not judged
  CHECK(applyGate(r).level == GateLevel::Usable);
}

TEST_CASE("gate: residuals many times the stated noise are said first, and red") {
  CalibrationResult r = solved(0.1, 0.001);
  aecal::NoiseModelReport n;
  n.model = "estimated";
  n.stated_mm = Eigen::Vector3d(0.1, 0.3, 0.05);
  n.used_mm = Eigen::Vector3d(0.9, 0.6, 0.45);  // ratios 9, 2, 9: within the default 10x
  r.noise_model = n;
  auto v = applyGate(r);
  CHECK(v.level == GateLevel::Usable);
  CHECK(v.noise_ratio == Approx(9.0).epsilon(1e-12));
  r.noise_model->used_mm = Eigen::Vector3d(0.9, 0.6, 0.6);  // axial 0.6 / 0.05 = 12x
  r.corner_sigma_mm = Eigen::Vector4d(0.5, 0.9, 0.2, 0.2);  // and a corner above its bound
  v = applyGate(r);
  CHECK(v.level == GateLevel::NotUsable);
  // The poor data come first in the headline, before the corner bound they make meaningless.
  CHECK(v.headline.rfind("NOT USABLE: the residuals say the image noise is 12x the stated "
                         "sigmas (axial 0.6 vs 0.05 mm; bound 10x",
                         0) == 0);
  CHECK(mentions(v, "worst corner sigma 0.9 mm is above the bound 0.8 mm"));
  r.gate.max_noise_ratio = 20;  // --max-noise-ratio 20: the noise ratio passes, the corner not
  CHECK(applyGate(r).headline.rfind("NOT USABLE: worst corner sigma 0.9 mm", 0) == 0);
}

TEST_CASE("gate: a reader's warning makes a usable result amber and is shown") {
  CalibrationResult r = solved(0.1, 0.001);
  // A named string, not a literal pushed in place: GCC 12 -O3 misreads the inlined copy of a
  // short literal as out of bounds (-Warray-bounds false positive).
  const std::string warning = "d.csv: 3 recorded rotations were projected";
  r.warnings.assign(1, warning);
  const auto v = applyGate(r);
  CHECK(v.level == GateLevel::Marginal);
  CHECK(mentions(v, "3 recorded rotations were projected"));
}

TEST_CASE("gate: criteria outside their ranges are refused with the field named") {
  aecal::GateCriteria g;
  std::string why;
  CHECK(g.isValid(&why));
  g.max_corner_sigma_mm = 0;
  CHECK_FALSE(g.isValid(&why));
  CHECK(why.find("max_corner_sigma_mm") != std::string::npos);
  g = {};
  g.max_rotation_sigma_deg = NAN;
  CHECK_FALSE(g.isValid(&why));
  CHECK(why.find("max_rotation_sigma_deg") != std::string::npos);
  g = {};
  g.max_scale_ratio = 0.9;
  CHECK_FALSE(g.isValid(&why));
  CHECK(why.find("max_scale_ratio") != std::string::npos);
  g = {};
  g.max_noise_ratio = 0.5;
  CHECK_FALSE(g.isValid(&why));
  CHECK(why.find("max_noise_ratio") != std::string::npos);
}
