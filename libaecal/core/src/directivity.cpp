// The AE's directivity from a searched collection's TC profiles (docs/solvers.md
// "Directivity correction").
#include "aecal/core/directivity.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "aecal/core/observability.hpp"  // meanImageRotation, imageRotationFrom

namespace aecal {

namespace {

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

double counterCeilingTc(const std::vector<double>& tcs) {
  double top = -std::numeric_limits<double>::infinity();
  for (const double tc : tcs) top = std::max(top, tc);
  const auto at_top = std::count(tcs.begin(), tcs.end(), top);
  return at_top >= 3 ? top : std::numeric_limits<double>::infinity();
}

std::optional<TcProfilePeak> fitTcProfile(const std::vector<TcSample>& profile) {
  std::vector<double> tcs;
  for (const TcSample& t : profile) tcs.push_back(t.tc);
  const double ceiling = counterCeilingTc(tcs);
  double wsum = 0, s0 = 0;
  std::vector<const TcSample*> lit;
  for (const TcSample& t : profile)
    if (t.tc >= kProfileFloorTc && t.tc < ceiling) {
      lit.push_back(&t);
      wsum += t.tc;
      s0 += t.tc * t.y_mm;
    }
  if (lit.size() < 3) return std::nullopt;
  s0 /= wsum;
  std::vector<double> pos;
  for (const TcSample* t : lit) pos.push_back(t->y_mm);
  std::sort(pos.begin(), pos.end());
  int distinct = 1;
  for (std::size_t i = 1; i < pos.size(); ++i) distinct += pos[i] - pos[i - 1] > 1e-3 ? 1 : 0;
  if (distinct < 3) return std::nullopt;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const TcSample* t : lit) {
    const double u = t->y_mm - s0;
    const Eigen::Vector3d row(1.0, u, u * u);
    A += t->tc * row * row.transpose();
    b += t->tc * std::log(static_cast<double>(t->tc)) * row;
  }
  const Eigen::Vector3d x = A.ldlt().solve(b);
  if (!(x(2) < 0) || !x.allFinite()) return std::nullopt;
  const double u = -x(1) / (2.0 * x(2));
  return TcProfilePeak{s0 + u, std::sqrt(-1.0 / (2.0 * x(2))),
                       std::exp(x(0) + x(1) * u + x(2) * u * u)};
}

std::vector<std::optional<TcProfilePeak>> usableProfilePeaks(const std::vector<Observation>& obs) {
  std::vector<std::optional<TcProfilePeak>> peak(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (obs[i].tc_profile.empty()) continue;
    peak[i] = fitTcProfile(obs[i].tc_profile);
    if (peak[i] && !(std::abs(peak[i]->mu_mm) <= 2.0 * peak[i]->sigma_mm)) peak[i].reset();
  }
  return peak;
}

std::vector<bool> atCommonSensitivity(const std::vector<Observation>& obs,
                                      const std::vector<std::optional<TcProfilePeak>>& peaks) {
  const std::size_t n = std::min(obs.size(), peaks.size());
  std::map<std::optional<double>, std::size_t> count;
  for (std::size_t i = 0; i < n; ++i)
    if (peaks[i]) ++count[obs[i].ae_sensitivity];
  // The setting with most usable profiles; of equals, the first seen.
  std::optional<std::optional<double>> common;
  for (std::size_t i = 0; i < n; ++i)
    if (peaks[i] && (!common || count[obs[i].ae_sensitivity] > count[*common]))
      common = obs[i].ae_sensitivity;
  std::vector<bool> out(obs.size(), false);
  for (std::size_t i = 0; i < n; ++i) out[i] = peaks[i] && obs[i].ae_sensitivity == *common;
  return out;
}

namespace {

using Peaks = std::vector<std::optional<TcProfilePeak>>;

/// a, theta0 from the least-squares coefficients b = (b0, bx, by, b2) of
/// peak = b0 + bx theta_x + by theta_y + b2 theta^2, which is c (1 - a |theta - theta0|^2):
/// theta0 = -(bx, by) / (2 b2), c = b0 - (bx^2 + by^2) / (4 b2), a = -b2 / c; and the gradient
/// of a in b (for the delta method).
struct CurvatureAndAxis {
  double a = 0;
  Eigen::Vector2d theta0 = Eigen::Vector2d::Zero();
  Eigen::Vector4d grad_a = Eigen::Vector4d::Zero();
};
CurvatureAndAxis curvatureAndAxis(const Eigen::Vector4d& b) {
  CurvatureAndAxis out;
  const double q = b(1) * b(1) + b(2) * b(2);
  const double c = b(0) - q / (4.0 * b(3));
  out.theta0 = -b.segment<2>(1) / (2.0 * b(3));
  out.a = -b(3) / c;
  // a = -b2 / c: da = (b2 / c^2) dc - db2 / c, dc = db0 - bx dbx / (2 b2) - by dby / (2 b2)
  // + q db2 / (4 b2^2).
  const double k = b(3) / (c * c);
  out.grad_a = Eigen::Vector4d(k, -k * b(1) / (2.0 * b(3)), -k * b(2) / (2.0 * b(3)),
                               k * q / (4.0 * b(3) * b(3)) - 1.0 / c);
  return out;
}

std::optional<DirectivityModel> fitDirectivity(const std::vector<Observation>& obs,
                                               const Peaks& peak,
                                               const Eigen::Matrix3d& tool_R_image) {
  const Eigen::Matrix3d R_mean = meanImageRotation(obs, tool_R_image);
  // peak = b0 + bx theta_x + by theta_y + b2 theta^2 by least squares over the usable profiles,
  // theta the beam's tilt from the mean image orientation: the AE's axis need not be the
  // collection's mean beam direction (an adaptive protocol's poses are not symmetric about it).
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  Eigen::Vector4d Atb = Eigen::Vector4d::Zero();
  std::vector<Eigen::Vector4d> rows(obs.size(), Eigen::Vector4d::Zero());
  const std::vector<bool> fitted = atCommonSensitivity(obs, peak);
  int m = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!fitted[i]) continue;
    const Eigen::Vector3d t = imageRotationFrom(obs[i], tool_R_image, R_mean);
    rows[i] = Eigen::Vector4d(1.0, t.x(), t.y(), t.head<2>().squaredNorm());
    AtA += rows[i] * rows[i].transpose();
    Atb += peak[i]->tc * rows[i];
    ++m;
  }
  if (m < kDirectivityMinProfiles) return std::nullopt;
  // The tilts must spread: the variance of theta^2 over the profiles at least ((5 deg)^2)^2,
  // and the design must determine all four coefficients.
  const double mean_t2 = AtA(0, 3) / m;
  const double spread = AtA(3, 3) / m - mean_t2 * mean_t2;
  const double min_spread = std::pow(5.0 * 3.14159265358979323846 / 180.0, 4);
  const Eigen::FullPivLU<Eigen::Matrix4d> lu(AtA);
  if (!(spread >= min_spread) || lu.rank() < 4) return std::nullopt;
  const Eigen::Matrix4d AtA_inv = lu.inverse();
  const Eigen::Vector4d beta = AtA_inv * Atb;
  if (!(beta(3) < 0)) return std::nullopt;  // no peak towards an axis
  double ss = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!fitted[i]) continue;
    const double r = peak[i]->tc - rows[i].dot(beta);
    ss += r * r;
  }
  const Eigen::Matrix4d cov = AtA_inv * (ss / std::max(1, m - 4));
  const CurvatureAndAxis est = curvatureAndAxis(beta);
  if (!std::isfinite(est.a) || !(est.a > 0)) return std::nullopt;
  DirectivityModel out;
  out.profiles = m;
  out.a = est.a;
  out.a_sigma = std::sqrt(std::max(0.0, est.grad_a.dot(cov * est.grad_a)));
  if (!(out.a > 2.0 * out.a_sigma)) return std::nullopt;
  // The axis: the mean image orientation turned by theta0 about its own x and y.
  const Eigen::Vector3d theta0(est.theta0.x(), est.theta0.y(), 0.0);
  out.base_R_axis_image =
      R_mean * (theta0.norm() > 0 ? Eigen::AngleAxisd(theta0.norm(), theta0.normalized()).matrix()
                                  : Eigen::Matrix3d::Identity());
  return out;
}

DirectivityCorrection shiftsFor(const DirectivityModel& model, const std::vector<Observation>& obs,
                                const Peaks& peak, const Eigen::Matrix3d& tool_R_image) {
  DirectivityCorrection out;
  out.model = model;
  out.y_mm.assign(obs.size(), 0.0);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!peak[i]) continue;
    const Eigen::Vector3d tilt = imageRotationFrom(obs[i], tool_R_image, model.base_R_axis_image);
    const double z = std::max(1.0, obs[i].p_image.z());
    const double S = std::max(kDirectivityAtCutoff, 1.0 - model.a * tilt.head<2>().squaredNorm());
    const double sb = peak[i]->sigma_mm;
    out.y_mm[i] = 2.0 * model.a * sb * sb * tilt.x() / (z * S);
    out.largest_mm = std::max(out.largest_mm, std::abs(out.y_mm[i]));
  }
  out.text = "directivity correction (S = 1 - a theta^2, a = " + fixed(model.a, 2) +
             " /rad^2, sigma " + fixed(model.a_sigma, 2) + ", from " +
             std::to_string(model.profiles) +
             " peak TCs; AE moved off the image plane by up to " + fixed(out.largest_mm, 3) +
             " mm)";
  return out;
}

}  // namespace

std::optional<DirectivityModel> estimateDirectivity(const std::vector<Observation>& obs,
                                                    const Eigen::Matrix3d& tool_R_image) {
  return fitDirectivity(obs, usableProfilePeaks(obs), tool_R_image);
}

DirectivityCorrection directivityShifts(const DirectivityModel& model,
                                        const std::vector<Observation>& obs,
                                        const Eigen::Matrix3d& tool_R_image) {
  return shiftsFor(model, obs, usableProfilePeaks(obs), tool_R_image);
}

std::optional<DirectivityCorrection> estimateDirectivityCorrection(
    const std::vector<Observation>& obs, const Eigen::Matrix3d& tool_R_image) {
  const Peaks peak = usableProfilePeaks(obs);  // fitted once for both steps
  const std::optional<DirectivityModel> model = fitDirectivity(obs, peak, tool_R_image);
  if (!model) return std::nullopt;
  DirectivityCorrection out = shiftsFor(*model, obs, peak, tool_R_image);
  if (out.largest_mm < kDirectivityMinShiftMm) return std::nullopt;
  return out;
}

std::vector<Observation> withDirectivityCorrection(std::vector<Observation> obs,
                                                   const DirectivityCorrection& correction) {
  for (std::size_t i = 0; i < obs.size() && i < correction.y_mm.size(); ++i)
    obs[i].p_image.y() = correction.y_mm[i];
  return obs;
}

}  // namespace aecal
