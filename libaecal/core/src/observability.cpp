// The observability verdict (docs/solvers.md "Observability"); declarations and the design's
// documentation in aecal/core/observability.hpp.
#include "aecal/core/observability.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "aecal/core/closed_form.hpp"  // detail::projectToSO3
#include "aecal/core/se3.hpp"
#include "scaled_normal.hpp"

namespace aecal {
namespace detail {

void designBlock(const Observation& o, Eigen::Matrix<double, 3, 12>& A_i, Eigen::Vector3d& b_i) {
  const Eigen::Matrix3d R = o.base_T_tool.linear();
  A_i.block<3, 3>(0, 0) = o.p_image.x() * R;
  A_i.block<3, 3>(0, 3) = o.p_image.z() * R;
  A_i.block<3, 3>(0, 6) = R;
  A_i.block<3, 3>(0, 9) = -Eigen::Matrix3d::Identity();
  b_i = -o.base_T_tool.translation();
}

void checkFinite(const std::vector<Observation>& observations) {
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const auto& o = observations[i];
    if (!o.base_T_tool.matrix().allFinite() || !o.p_image.allFinite()) {
      throw InvalidArgument("observation " + std::to_string(i) +
                            ": base_T_tool or p_image is not finite (NaN or Inf); remove or "
                            "re-record it");
    }
  }
}

ClosedFormDesign accumulateDesign(const std::vector<Observation>& observations) {
  using Mat3 = Eigen::Matrix3d;
  Mat3 Gxx = Mat3::Zero(), Gxz = Mat3::Zero(), Gx = Mat3::Zero(), Gzz = Mat3::Zero(),
       Gz = Mat3::Zero(), G1 = Mat3::Zero();
  Mat3 Rx = Mat3::Zero(), Rz = Mat3::Zero(), R1 = Mat3::Zero();
  Eigen::Vector3d bx = Eigen::Vector3d::Zero(), bz = Eigen::Vector3d::Zero(),
                  b1 = Eigen::Vector3d::Zero(), t1 = Eigen::Vector3d::Zero();
  for (const auto& o : observations) {
    const Mat3 R = o.base_T_tool.linear();
    const Eigen::Vector3d t = o.base_T_tool.translation();
    const double x = o.p_image.x(), z = o.p_image.z();
    Mat3 G;
    G.noalias() = R.transpose().lazyProduct(R);
    Gxx += (x * x) * G;
    Gxz += (x * z) * G;
    Gx += x * G;
    Gzz += (z * z) * G;
    Gz += z * G;
    G1 += G;
    Rx += x * R;
    Rz += z * R;
    R1 += R;
    const Eigen::Vector3d Rtt = R.transpose() * t;
    bx += x * Rtt;
    bz += z * Rtt;
    b1 += Rtt;
    t1 += t;
  }
  ClosedFormDesign d;
  d.count = observations.size();
  const double n = static_cast<double>(d.count);
  auto& N = d.normal;
  N.block<3, 3>(0, 0) = Gxx;
  N.block<3, 3>(0, 3) = Gxz;
  N.block<3, 3>(0, 6) = Gx;
  N.block<3, 3>(0, 9) = -Rx.transpose();
  N.block<3, 3>(3, 3) = Gzz;
  N.block<3, 3>(3, 6) = Gz;
  N.block<3, 3>(3, 9) = -Rz.transpose();
  N.block<3, 3>(6, 6) = G1;
  N.block<3, 3>(6, 9) = -R1.transpose();
  N.block<3, 3>(9, 9) = n * Mat3::Identity();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < i; ++j)
      N.block<3, 3>(3 * i, 3 * j) = N.block<3, 3>(3 * j, 3 * i).transpose();
  }
  d.rhs << -bx, -bz, -b1, t1;
  return d;
}

Eigen::Vector3d rotationSpreadRad(const std::vector<Observation>& observations) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& o : observations) sum += o.base_T_tool.linear();
  Eigen::JacobiSVD<Eigen::Matrix3d> polar(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R_mean = polar.matrixU() * polar.matrixV().transpose();
  if (R_mean.determinant() < 0) {
    Eigen::Matrix3d U = polar.matrixU();
    U.col(2) *= -1;
    R_mean = U * polar.matrixV().transpose();
  }
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& o : observations) {
    const Eigen::AngleAxisd aa(R_mean.transpose() * o.base_T_tool.linear());
    const Eigen::Vector3d w = aa.angle() * aa.axis();
    scatter += w * w.transpose();
  }
  scatter /= static_cast<double>(std::max<std::size_t>(observations.size(), 1));
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(scatter);
  return svd.singularValues().cwiseMax(0.0).cwiseSqrt();
}

PointSpread pointSpread(const std::vector<Observation>& observations) {
  PointSpread ps;
  if (observations.empty()) return ps;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& o : observations) mean += Eigen::Vector2d(o.p_image.x(), o.p_image.z());
  mean /= static_cast<double>(observations.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& o : observations) {
    const Eigen::Vector2d d = Eigen::Vector2d(o.p_image.x(), o.p_image.z()) - mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(observations.size());
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(cov);
  ps.along = std::sqrt(std::max(svd.singularValues()(0), 0.0));
  ps.across = std::sqrt(std::max(svd.singularValues()(1), 0.0));
  ps.depth = std::sqrt(std::max(cov(1, 1), 0.0));
  return ps;
}

std::string formatNumber(double v) {
  char buf[32];
  const std::to_chars_result r =
      std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 3);
  return std::string(buf, r.ptr);
}

Observability assessDesign(std::size_t count, const std::vector<double>& singular_values,
                           const std::vector<Observation>& observations,
                           const ObservabilityOptions& opt) {
  Observability ob;
  ob.threshold = opt.min_relative_singular_value;
  constexpr double kDeg = 180.0 / M_PI;
  if (count < 4) {
    ob.observable = false;
    ob.verdict = "too few observations";
    ob.message = "too few observations: " + std::to_string(count) +
                 " given, the closed form needs at least 4 (12 unknowns, 3 equations each); "
                 "record more poses";
    if (count > 0) {
      ob.singular_values = singular_values;
      ob.condition_number = std::numeric_limits<double>::infinity();
    }
    return ob;
  }
  ob.singular_values = singular_values;
  const double s_max = ob.singular_values.front();
  const double s_min = ob.singular_values.back();
  ob.condition_number = s_min > 0 ? s_max / s_min : std::numeric_limits<double>::infinity();
  const double relative = s_max > 0 ? s_min / s_max : 0.0;
  const std::string numbers = "smallest relative singular value " + formatNumber(relative) +
                              " (threshold " + formatNumber(opt.min_relative_singular_value) +
                              "), condition number " + formatNumber(ob.condition_number);
  if (relative >= opt.min_relative_singular_value) {
    ob.observable = true;
    ob.verdict = "observable";
    ob.message = "observable: " + numbers;
    return ob;
  }
  ob.observable = false;
  // Name the cause, most degenerate first.
  const Eigen::Vector3d rot = rotationSpreadRad(observations);
  const PointSpread pts = pointSpread(observations);
  if (pts.along < opt.min_point_spread_mm) {
    ob.verdict = "AE at one image position";
    ob.message = "AE at one image position (spread " + formatNumber(pts.along) +
                 "): move the AE to different lateral and axial positions in the image; " + numbers;
  } else if (rot(0) < opt.min_rotation_spread_rad) {
    ob.verdict = "translations only";
    ob.message = "translations only (rotation spread " + formatNumber(rot(0) * kDeg) +
                 " deg): add poses rotated about at least two different axes; " + numbers;
  } else if (rot(1) < opt.min_rotation_spread_rad) {
    ob.verdict = "rotations about one axis only";
    ob.message = "rotations about one axis only (spread about a second axis " +
                 formatNumber(rot(1) * kDeg) + " deg): add poses rotated about a second axis; " +
                 numbers;
  } else if (pts.depth < opt.min_point_spread_mm) {
    ob.verdict = "AE points at one depth";
    ob.message = "AE points at one depth (axial spread " + formatNumber(pts.depth) +
                 "): place the AE at different depths in the image; " + numbers;
  } else if (pts.across < opt.min_point_spread_mm) {
    ob.verdict = "AE points on one line";
    ob.message = "AE points on one line in the image (spread across it " +
                 formatNumber(pts.across) +
                 "): place the AE at positions that span an area of the image; " + numbers;
  } else {
    ob.verdict = "ill-conditioned";
    ob.message = "ill-conditioned: no single cause found (rotation spreads " +
                 formatNumber(rot(0) * kDeg) + ", " + formatNumber(rot(1) * kDeg) +
                 " deg); use larger rotations about all three axes and a wider spread of AE "
                 "positions; " +
                 numbers;
  }
  return ob;
}

}  // namespace detail

Eigen::Matrix3d meanImageRotation(const std::vector<Observation>& observations,
                                  const Eigen::Matrix3d& tool_R_image) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& o : observations) sum += o.base_T_tool.linear() * tool_R_image;
  return detail::projectToSO3(sum);
}

Eigen::Vector3d imageRotationFrom(const Observation& observation,
                                  const Eigen::Matrix3d& tool_R_image,
                                  const Eigen::Matrix3d& base_R_reference_image) {
  return so3::log(Eigen::Matrix3d(base_R_reference_image.transpose() *
                                  observation.base_T_tool.linear() * tool_R_image));
}

Observability assessObservability(const std::vector<Observation>& observations, bool estimate_scale,
                                  const ObservabilityOptions& opt) {
  detail::checkFinite(observations);
  const detail::ClosedFormDesign design = detail::accumulateDesign(observations);
  const detail::ScaledNormal<12> scaled(design.normal);
  Observability ob = detail::assessDesign(design.count, scaled.singularValues(), observations, opt);
  if (estimate_scale) ob.message += " (lateral and axial scale estimated)";
  return ob;
}

Observability assessObservability(const std::vector<Observation>& observations,
                                  bool estimate_scale) {
  return assessObservability(observations, estimate_scale, ObservabilityOptions{});
}

}  // namespace aecal
