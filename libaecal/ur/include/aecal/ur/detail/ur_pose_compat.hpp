#pragma once
// Transitional: core/ur_pose.hpp (fromUrPose / toUrPose) is being written in parallel. Until it
// exists this header supplies the same two functions with the contract's signatures.
#if __has_include("aecal/core/ur_pose.hpp")
#include "aecal/core/ur_pose.hpp"
#else
#include <Eigen/Geometry>

namespace aecal {
/// UR pose p[x, y, z, rx, ry, rz] (metres, rotation vector [rad]) -> base_T_tool [mm].
inline Eigen::Isometry3d fromUrPose(const Eigen::Matrix<double, 6, 1>& x_m_rotvec) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d r = x_m_rotvec.tail<3>();
  const double angle = r.norm();
  if (angle > 0) T.linear() = Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
  T.translation() = x_m_rotvec.head<3>() * 1000.0;
  return T;
}
/// base_T_tool [mm] -> UR pose (metres, rotation vector with angle in [0, pi]).
inline Eigen::Matrix<double, 6, 1> toUrPose(const Eigen::Isometry3d& base_T_tool_mm) {
  Eigen::Matrix<double, 6, 1> x;
  x.head<3>() = base_T_tool_mm.translation() / 1000.0;
  const Eigen::AngleAxisd aa(base_T_tool_mm.linear());
  x.tail<3>() = aa.axis() * aa.angle();
  return x;
}
}  // namespace aecal
#endif
