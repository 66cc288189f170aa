#pragma once
/// \file
/// First-order spread of a weighted least-squares calibration, written out for tests (not the
/// library's covariance code, which it checks): the sandwich covariance of the estimator that
/// whitens the image-frame residual with `weights` when the image noise really has the sigmas
/// `truth`, and its corner sigmas. With weights == truth it is the Cramér-Rao bound.
///
/// Parameters (rho, omega, P), X exp(xi^) as in aecal/core/result.hpp. Base-frame residual
/// e_i = B_i X exp(xi^) (p_i + dp_i) - P: J_i = [R_i, -R_i [p_i]x, -I], R_i = R_Bi R_X; the
/// image noise dp_i ~ N(0, S) enters as R_i dp_i, covariance C_i = R_i S R_i^T, and whitening
/// in the image frame is the weight W_i = R_i diag(weights)^-2 R_i^T. Estimator covariance
/// F^-1 (sum J^T W C_true W J) F^-1 with F = sum J^T W J. Corner k: sqrt(trace(G Cov_X G^T)),
/// G = R_X [I, -[c_k]x].

#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "aecal/core/dataset.hpp"
#include "aecal/core/probe.hpp"

namespace aecal::test {

inline Eigen::Matrix3d hatOf(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// Corner sigmas [mm] (A-D, ProbeGeometry::corners) of X estimated from `observations` with
/// image-frame weights `weights` (lateral, elevational, axial sigmas [mm]) when the noise has
/// sigmas `truth`, to first order at `tool_T_image`.
inline Eigen::Vector4d predictedCornerSigmaMm(const std::vector<Observation>& observations,
                                              const Eigen::Isometry3d& tool_T_image,
                                              const Eigen::Vector3d& weights,
                                              const Eigen::Vector3d& truth,
                                              const ProbeGeometry& probe) {
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  const Eigen::Matrix3d S_true = truth.array().square().matrix().asDiagonal();
  const Eigen::Matrix3d S_w_inv = weights.array().square().inverse().matrix().asDiagonal();
  Mat9 F = Mat9::Zero(), meat = Mat9::Zero();
  for (const Observation& ob : observations) {
    const Eigen::Matrix3d R = ob.base_T_tool.linear() * tool_T_image.linear();
    Eigen::Matrix<double, 3, 9> J;
    J << R, -R * hatOf(ob.p_image), -Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d W = R * S_w_inv * R.transpose();
    const Eigen::Matrix3d C = R * S_true * R.transpose();
    F += J.transpose() * W * J;
    meat += J.transpose() * W * C * W * J;
  }
  const Mat9 F_inv = F.inverse();
  const Mat9 cov = F_inv * meat * F_inv;
  Eigen::Vector4d out;
  const auto corners = probe.corners();
  for (int k = 0; k < 4; ++k) {
    Eigen::Matrix<double, 3, 6> G;
    G << tool_T_image.linear(),
        -tool_T_image.linear() * hatOf(corners[static_cast<std::size_t>(k)]);
    out[k] = std::sqrt((G * cov.topLeftCorner<6, 6>() * G.transpose()).trace());
  }
  return out;
}

}  // namespace aecal::test
