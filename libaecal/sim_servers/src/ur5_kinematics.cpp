#include "aecal/sim_servers/ur5_kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace aecal::sim_servers {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr const std::array<double, 6>& kD = kUr5DhD;  // [mm]
constexpr const std::array<double, 6>& kA = kUr5DhA;  // [mm]
constexpr const std::array<double, 6>& kAlpha = kUr5DhAlpha;

/// One DH link: Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d link(std::size_t i, double theta) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(kA[i], 0.0, kD[i]));
  t.rotate(Eigen::AngleAxisd(kAlpha[i], Eigen::Vector3d::UnitX()));
  return t;
}

double wrap(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

/// acos for an argument that rounding may push just past +-1 (a pose on the edge of reach).
std::optional<double> acosTolerant(double c) {
  constexpr double kSlack = 1e-10;
  if (std::abs(c) > 1.0 + kSlack) return std::nullopt;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

}  // namespace

Eigen::Isometry3d ur5Forward(const Ur5Joints& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < 6; ++i) t = t * link(i, q[i]);
  return t;
}

std::vector<Ur5Joints> ur5Inverse(const Eigen::Isometry3d& base_T_flange, double q6_hint) {
  const Eigen::Matrix3d r = base_T_flange.linear();
  const Eigen::Vector3d x6 = r.col(0), y6 = r.col(1), z6 = r.col(2);
  // Wrist centre (frame 5 origin): d6 back along the flange axis.
  const Eigen::Vector3d p05 = base_T_flange.translation() - kD[5] * z6;
  // Joints 2-4 move in the plane normal to z1 = (sin q1, -cos q1, 0), which the wrist centre
  // lies d4 off: p05 . z1 = d4, i.e. rho sin(q1 - phi) = d4.
  const double rho = std::hypot(p05.x(), p05.y());
  std::vector<Ur5Joints> out;
  if (rho < kD[3]) return out;  // wrist centre inside the shoulder cylinder: unreachable
  const double phi = std::atan2(p05.y(), p05.x());
  const double psi = std::asin(kD[3] / rho);
  for (const double q1 : {phi + psi, phi + kPi - psi}) {
    const double s1 = std::sin(q1), c1 = std::cos(q1);
    // z6 . z1 = cos q5; x6 . z1 = sin q5 cos q6; y6 . z1 = -sin q5 sin q6.
    const auto q5_abs = acosTolerant(z6.x() * s1 - z6.y() * c1);
    if (!q5_abs) continue;
    for (const double q5 : {*q5_abs, -*q5_abs}) {
      const double s5 = std::sin(q5);
      double q6 = q6_hint;
      if (std::abs(s5) > 1e-12) {
        q6 = std::atan2(-(y6.x() * s1 - y6.y() * c1) / s5, (x6.x() * s1 - x6.y() * c1) / s5);
      }
      // The planar chain 2-3-4: T14 = A1^-1 T (A5 A6)^-1 has translation
      // (a2 c2 + a3 c23, a2 s2 + a3 s23, d4) and rotation Rz(q2 + q3 + q4) Rx(pi/2).
      const Eigen::Isometry3d t14 =
          link(0, q1).inverse() * base_T_flange * (link(4, q5) * link(5, q6)).inverse();
      const double px = t14.translation().x(), py = t14.translation().y();
      const double c3 = (px * px + py * py - kA[1] * kA[1] - kA[2] * kA[2]) / (2.0 * kA[1] * kA[2]);
      const auto q3_abs = acosTolerant(c3);
      if (!q3_abs) continue;
      const double q234 = std::atan2(t14.linear()(1, 0), t14.linear()(0, 0));
      for (const double q3 : {*q3_abs, -*q3_abs}) {
        const double q2 =
            std::atan2(py, px) - std::atan2(kA[2] * std::sin(q3), kA[1] + kA[2] * std::cos(q3));
        const double q4 = q234 - q2 - q3;
        out.push_back({wrap(q1), wrap(q2), wrap(q3), wrap(q4), wrap(q5), wrap(q6)});
      }
    }
  }
  return out;
}

std::optional<Ur5Joints> ur5InverseNearest(const Eigen::Isometry3d& base_T_flange,
                                           const Ur5Joints& q_ref) {
  std::optional<Ur5Joints> best;
  double best_d2 = 0.0;
  for (Ur5Joints q : ur5Inverse(base_T_flange, q_ref[5])) {
    double d2 = 0.0;
    for (std::size_t i = 0; i < 6; ++i) {
      q[i] = q_ref[i] + wrap(q[i] - q_ref[i]);
      d2 += (q[i] - q_ref[i]) * (q[i] - q_ref[i]);
    }
    if (!best || d2 < best_d2) {
      best = q;
      best_d2 = d2;
    }
  }
  return best;
}

}  // namespace aecal::sim_servers
