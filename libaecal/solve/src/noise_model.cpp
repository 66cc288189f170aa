// The noise model and the scale test of calibrate() (docs/solvers.md "Noise model", "Scale
// test"); declared in noise_model.hpp.
#include "noise_model.hpp"

#include <algorithm>
#include <map>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "aecal/core/closed_form.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/core/observability.hpp"

namespace aecal::detail {

TestSigmas robustAxisSigmas(const std::vector<Observation>& obs, const CalibrationResult& r,
                            double k_params, const NoiseSigmas& stated,
                            const Eigen::Vector3d& floor_mm) {
  std::vector<Eigen::Vector3d> e;
  e.reserve(obs.size());
  std::vector<double> a[3];
  for (auto& v : a) v.reserve(obs.size());
  for (const Observation& o : obs) {
    e.push_back(imageResidualMm(o, r.tool_T_image, r.P_base, r.scale));
    for (int k = 0; k < 3; ++k) a[k].push_back(std::abs(e.back()[k]));
  }
  const double n = static_cast<double>(obs.size());
  Eigen::Vector3d mad;
  for (int k = 0; k < 3; ++k) {
    auto mid = a[k].begin() + static_cast<std::ptrdiff_t>(a[k].size() / 2);
    std::nth_element(a[k].begin(), mid, a[k].end());
    mad[k] = std::max({kNoiseFloor * stated.vector()[k], floor_mm[k],
                       1.4826 * *mid * std::sqrt(n / std::max(1.0, n - k_params / 3.0))});
  }
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  double m = 0;
  for (const Eigen::Vector3d& v : e) {
    if (v.cwiseQuotient(mad).norm() <= kChi3Sigma999) {
      ss += v.cwiseProduct(v);
      m += 1;
    }
  }
  TestSigmas t;
  t.dof = m - k_params / 3.0;
  if (t.dof < 1.0) {
    t.sigma = {mad[0], mad[1], mad[2]};
    t.dof = std::max(1.0, 0.4 * (n - k_params / 3.0));
    return t;
  }
  Eigen::Vector3d s;
  for (int k = 0; k < 3; ++k) {
    s[k] = std::max({kNoiseFloor * stated.vector()[k], floor_mm[k], std::sqrt(ss[k] / t.dof)});
  }
  t.sigma = {s[0], s[1], s[2]};
  return t;
}

Eigen::Vector3d quantisationFloorMm(const std::vector<Observation>& obs,
                                    const ProbeGeometry& probe) {
  Eigen::Vector3d floor = Eigen::Vector3d::Zero();
  if (obs.size() < 3) return floor;
  // On the grid: x / q + offset is a whole number (offset (n + 1) / 2 laterally, 0 axially).
  const auto onGrid = [&](int axis, double q, double offset) {
    if (!(q > 0) || !std::isfinite(q)) return false;
    for (const Observation& o : obs) {
      const double u = o.p_image[axis] / q + offset;
      if (!std::isfinite(u) || std::abs(u - std::round(u)) > 1e-3) return false;
    }
    return true;
  };
  const double sqrt12 = std::sqrt(12.0);
  const double pitch = probe.pitchMm();
  if (onGrid(0, pitch, (probe.element_count + 1) / 2.0)) floor.x() = pitch / sqrt12;
  const double sample = 1000.0 * probe.sos_m_per_s / probe.sampling_rate_hz;
  if (onGrid(2, sample, 0.0)) floor.z() = sample / sqrt12;
  return floor;
}

/// Water temperature [C] whose speed of sound (Marczak 1997) is `sos`, if within 0..74 C
/// (where the formula rises monotonically).
std::optional<double> waterTemperatureForSos(double sos) {
  if (!(sos >= waterSpeedOfSoundMPerS(0.0) && sos <= waterSpeedOfSoundMPerS(74.0)))
    return std::nullopt;
  double lo = 0.0, hi = 74.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (waterSpeedOfSoundMPerS(mid) < sos ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// v with `decimals` decimals (std::to_chars: snprintf was a fifth of a 14-point solve).
std::string fixed(double v, int decimals) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  return r.ec == std::errc() ? std::string(buf, r.ptr) : std::string("?");
}

std::string sigmaText(const Eigen::Vector3d& s) {
  return "lateral " + detail::formatNumber(s[0]) + ", elevational " + detail::formatNumber(s[1]) +
         ", axial " + detail::formatNumber(s[2]) + " mm";
}

/// The score test of scale = (1, 1) at a solution that held it there (docs/solvers.md "Scale
/// test"): the one-step estimate delta = -(H^-1 g)_s of (log s_x, log s_z) from the 11-parameter
/// information H and gradient g, its covariance V = (H^-1 A H^-1)_ss under the noise model
/// (`ratio` as in Components::covariance), and S = delta^T V^-1 delta ~ chi-square(2).
ScaleTestReport scaleTest(const NoiseComponents& c, const Eigen::Vector3d& ratio, double alpha) {
  ScaleTestReport t;
  // The last two rows of H^-1 by one LDLT (no full inverse): U = H^-1 [e_9 e_10].
  const Matrix11 H = c.M[0] + c.M[1] + c.M[2];
  const Eigen::LDLT<Matrix11> ldlt(H);
  const Eigen::Matrix<double, 11, 1> piv = ldlt.vectorD().cwiseAbs();
  if (ldlt.info() != Eigen::Success || !(piv.minCoeff() > 1e-14 * piv.maxCoeff())) return t;
  Eigen::Matrix<double, 11, 2> E = Eigen::Matrix<double, 11, 2>::Zero();
  E(9, 0) = E(10, 1) = 1.0;
  const Eigen::Matrix<double, 11, 2> U = ldlt.solve(E);
  Matrix11 A = Matrix11::Zero();
  for (int a = 0; a < 3; ++a) A += ratio[a] * ratio[a] * c.M[a];
  t.tested = true;
  const Eigen::Vector2d delta = -(U.transpose() * c.g);
  const Eigen::Matrix2d Vs = U.transpose() * A * U;
  t.statistic = delta.dot(Vs.ldlt().solve(delta));
  t.p_value = std::exp(-0.5 * t.statistic);  // chi-square survival with 2 dof
  t.scale = delta.array().exp().matrix();
  t.sigma = t.scale.cwiseProduct(Vs.diagonal().cwiseSqrt());
  t.z = (t.scale - Eigen::Vector2d::Ones()).cwiseQuotient(t.sigma);
  t.significant = t.p_value < alpha;
  return t;
}

/// The scale test's verdict in words; `t.scale`, `t.sigma`, `t.z` are the final estimate's
/// when the scale was then estimated.
std::string scaleMessage(ScaleTestReport& t, double alpha, const ProbeGeometry& probe) {
  using detail::formatNumber;
  if (!t.tested) return "not run: the data do not determine the scales (rank deficient)";
  if (!t.significant) {
    return "scales consistent with 1 (lateral " + fixed(t.scale[0], 4) + " +- " +
           fixed(t.sigma[0], 4) + ", axial " + fixed(t.scale[1], 4) + " +- " +
           fixed(t.sigma[1], 4) + "; p = " + formatNumber(t.p_value) + ")";
  }
  std::string m;
  const double crit = std::sqrt(-2.0 * std::log(alpha));  // |z| that alone would reject
  if (std::abs(t.z[1]) >= std::min(3.0, crit) || std::abs(t.z[1]) >= std::abs(t.z[0])) {
    t.implied_sos_m_per_s = probe.sos_m_per_s * t.scale[1];
    m = "axial scale " + fixed(t.scale[1], 4) + " +- " + fixed(t.sigma[1], 4) + ", " +
        fixed(std::abs(t.z[1]), 0) + " sigma from 1: the speed of sound used, " +
        fixed(probe.sos_m_per_s, 0) + " m/s, looks wrong (the data imply " +
        fixed(t.implied_sos_m_per_s, 0) + " m/s";
    if (const auto T = waterTemperatureForSos(t.implied_sos_m_per_s)) {
      m += ", water at " + fixed(*T, 1) + " C";
    }
    m += "; water at 20 C is " + fixed(waterSpeedOfSoundMPerS(20.0), 0) + " m/s)";
  }
  if (std::abs(t.z[0]) >= std::min(3.0, crit)) {
    if (!m.empty()) m += "; ";
    m += "lateral scale " + fixed(t.scale[0], 4) + " +- " + fixed(t.sigma[0], 4) + ", " +
         fixed(std::abs(t.z[0]), 0) + " sigma from 1: the probe's aperture (" +
         formatNumber(probe.aperture_mm) + " mm over " + std::to_string(probe.element_count) +
         " elements) looks wrong";
  }
  return m + " (score test p = " + formatNumber(t.p_value) +
         "). The scales were therefore estimated, as --scale does; better, fix the SOS (or "
         "the probe geometry) and re-collect, or re-solve with --scale";
}

namespace {

/// Per observation, what the directivity's shift of its TC peak depends on (docs/solvers.md
/// "Mid-plane systematic").
struct DirectivityGeometry {
  /// Beam width of the observation's own profile (else the mean of the usable ones) [mm].
  std::vector<double> sigma_b_mm;
  std::vector<double> depth_mm;  ///< p's depth, at least 1 mm
  /// Rotation of its image from the collection's mean image orientation (chordal mean) [rad].
  std::vector<Eigen::Vector3d> tilt_rad;
  /// Its fitted peak TC over the brightest at the same board setting, in
  /// [kDirectivityAtCutoff, 1]; 1 without a usable profile.
  std::vector<double> relative_tc;
  /// The whole shift for a 1 rad tilt about image x of an AE with the paper's directivity,
  /// uncorrected: 2 (1 - kDirectivityAtCutoff) sigma_b^2 / (kDirectivityCutoffRad^2 z rel)
  /// [mm/rad].
  double uncorrectedCoupling(std::size_t i) const {
    return 2.0 * kPaperDirectivityA * sigma_b_mm[i] * sigma_b_mm[i] /
           (depth_mm[i] * relative_tc[i]);
  }
};

/// The geometry of every observation of `obs`, given their usable profile peaks.
DirectivityGeometry directivityGeometry(const std::vector<Observation>& obs,
                                        const Eigen::Matrix3d& R_image,
                                        const std::vector<std::optional<TcProfilePeak>>& peak) {
  const std::size_t n = obs.size();
  DirectivityGeometry g;
  double sigma_sum = 0;
  int m = 0;
  // The AE's relative sensitivity at each observation: its fitted peak TC over the largest read
  // at the same board setting (the brightest observation faces the AE; TCs at another setting
  // do not compare, directivity.hpp atCommonSensitivity), at least the sensitivity at the
  // cut-off.
  std::map<std::optional<double>, double> tc_top;  // per board setting
  for (std::size_t i = 0; i < n; ++i) {
    if (!peak[i]) continue;
    sigma_sum += peak[i]->sigma_mm;
    ++m;
    double& top = tc_top[obs[i].ae_sensitivity];
    top = std::max(top, peak[i]->tc);
  }
  const double sigma_mean = m > 0 ? sigma_sum / m : 0.0;
  // Tilt relative to the collection's mean image orientation (chordal mean).
  const Eigen::Matrix3d Rbar = meanImageRotation(obs, R_image);
  for (std::size_t i = 0; i < n; ++i) {
    g.tilt_rad.push_back(imageRotationFrom(obs[i], R_image, Rbar));
    g.depth_mm.push_back(std::max(1.0, obs[i].p_image.z()));
    g.sigma_b_mm.push_back(peak[i] ? peak[i]->sigma_mm : sigma_mean);
    const double top = peak[i] ? tc_top[obs[i].ae_sensitivity] : 0.0;
    g.relative_tc.push_back(top > 0 ? std::clamp(peak[i]->tc / top, kDirectivityAtCutoff, 1.0)
                                    : 1.0);
  }
  return g;
}

}  // namespace

std::vector<double> uncorrectedDirectivityShiftMm(const std::vector<Observation>& obs,
                                                  const Eigen::Matrix3d& R_image) {
  const std::vector<std::optional<TcProfilePeak>> peak = usableProfilePeaks(obs);
  std::vector<double> shift(obs.size(), 0.0);
  if (std::count_if(peak.begin(), peak.end(), [](const auto& p) { return p.has_value(); }) < 3)
    return shift;
  const DirectivityGeometry g = directivityGeometry(obs, R_image, peak);
  for (std::size_t i = 0; i < obs.size(); ++i)
    shift[i] = g.uncorrectedCoupling(i) * g.tilt_rad[i].x();
  return shift;
}

std::optional<MidPlaneSystematic> midPlaneSystematic(const std::vector<Observation>& obs,
                                                     const CalibrationResult& at,
                                                     const RefineOptions& ro,
                                                     const Components& comp,
                                                     const DirectivityCorrection* corrected) {
  if (!comp.H_inv || obs.empty()) return std::nullopt;
  const std::size_t n = obs.size();
  const std::vector<std::optional<TcProfilePeak>> peak = usableProfilePeaks(obs);
  std::vector<double> off, z;
  for (std::size_t i = 0; i < n; ++i) {
    if (!peak[i]) continue;
    off.push_back(peak[i]->mu_mm);
    z.push_back(obs[i].p_image.z());
  }
  const std::size_t m = off.size();
  if (m < 3) return std::nullopt;
  MidPlaneSystematic out;
  out.profiles = static_cast<int>(m);
  const double md = static_cast<double>(m);
  // Offset = b0 + b1 (z - zbar) by least squares, with the standard errors of b0 and b1.
  double zbar = 0, obar = 0;
  for (std::size_t j = 0; j < m; ++j) {
    zbar += z[j] / md;
    obar += off[j] / md;
  }
  double szz = 0, szo = 0;
  for (std::size_t j = 0; j < m; ++j) {
    szz += (z[j] - zbar) * (z[j] - zbar);
    szo += (z[j] - zbar) * (off[j] - obar);
  }
  const double b1 = szz > 1e-9 ? szo / szz : 0.0;
  double ss = 0;
  for (std::size_t j = 0; j < m; ++j) {
    const double r = off[j] - obar - b1 * (z[j] - zbar);
    ss += r * r;
  }
  const double s2 = ss / std::max(1.0, md - 2.0);
  const double se0 = std::sqrt(s2 / md), se1 = szz > 1e-9 ? std::sqrt(s2 / szz) : 0.0;
  // The shared error's size. X keeps the offset (it is not subtracted), so what the
  // covariance needs is its square: the estimate's square is biased up by its sampling
  // variance, E obar^2 = b0^2 + se0^2, so b0^2 is estimated by obar^2 - se0^2 (0 if negative:
  // no offset beyond the profiles' noise).
  out.offset_mm = obar;
  out.offset_sigma_mm = std::sqrt(std::max(0.0, obar * obar - se0 * se0));
  out.slope = b1;
  out.slope_sigma = std::sqrt(std::max(0.0, b1 * b1 - se1 * se1));

  const DirectivityGeometry g = directivityGeometry(obs, at.tool_T_image.linear(), peak);

  // Each pattern: the elevational offsets a_i [mm] for sigma 1 of its parameter.
  std::vector<double> a_off(n, 0.0), a_slope(n, 0.0), a_dir(n, 0.0);
  double coupling_sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    a_off[i] = out.offset_sigma_mm;
    a_slope[i] = out.slope_sigma * (obs[i].p_image.z() - zbar);
    double kappa = 0;  // the pattern's size for a 1 rad tilt about image x [mm/rad]
    if (corrected && peak[i]) {
      // Corrected: what is left is the error of the fitted a, shared by every observation.
      const double sb = g.sigma_b_mm[i];
      const double S = std::max(kDirectivityAtCutoff,
                                1.0 - corrected->model.a * g.tilt_rad[i].head<2>().squaredNorm());
      kappa = 2.0 * corrected->model.a_sigma * sb * sb / (g.depth_mm[i] * S);
    } else {
      kappa = g.uncorrectedCoupling(i);
    }
    a_dir[i] = kappa * g.tilt_rad[i].x();
    coupling_sum += kappa;
  }
  out.coupling_mm = coupling_sum / static_cast<double>(n);

  // The parameter shift H^-1 J^T W a: the whitened gradient J^T e changes by -J^T W a when
  // every p_image moves by a along y (the Jacobian does not depend on p's y).
  auto shift = [&](const std::vector<double>& a) {
    std::vector<Observation> moved = obs;
    for (std::size_t i = 0; i < n; ++i) moved[i].p_image.y() += a[i];
    const NoiseComponents c = noiseComponents(moved, at, ro);
    const Eigen::Matrix<double, 11, 1> d = comp.c.g - c.g;
    return Eigen::Matrix<double, 11, 1>(*comp.H_inv * d);
  };
  for (const auto* a : {&a_off, &a_slope, &a_dir}) {
    const Eigen::Matrix<double, 11, 1> dx = shift(*a);
    out.covariance += dx * dx.transpose();
  }
  out.text = "; plus the mid-plane systematic of the TC-peak search (" + std::to_string(m) +
             " profiles): shared elevational offset " + fixed(out.offset_mm, 3) + " mm (sigma " +
             fixed(out.offset_sigma_mm, 3) + "), its depth slope " + fixed(out.slope, 4) +
             " mm/mm (sigma " + fixed(out.slope_sigma, 4) + "), " +
             (corrected ? "the directivity correction's uncertainty " : "directivity coupling ") +
             fixed(out.coupling_mm, 3) + " mm/rad (docs/solvers.md \"Mid-plane systematic\")";
  return out;
}

}  // namespace aecal::detail
