#pragma once
/// \file
/// Universal Robots pose vectors <-> rigid transforms in millimetres.
///
/// A UR controller (RTDE `actual_TCP_pose`, URScript `p[...]`) reports the tooltip pose in the
/// robot base as p = (x, y, z, rx, ry, rz): position in metres and a rotation vector
/// r = theta * axis in radians (not RPY). Inside libaecal lengths are millimetres, so the
/// adapters convert here, once: base_T_tool = [exp([r]x), 1000 (x, y, z); 0, 1].
///
/// Near theta = pi the rotation vector is not unique: r and -r with |r| = pi are the same
/// rotation, and a controller may report either (it keeps |r| <= pi and the sign can flip
/// between two readings of the same pose). Compare UR poses as transforms, never as vectors.

#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aecal/core/error.hpp"
#include "aecal/core/se3.hpp"

namespace aecal {

/// UR pose vector (x, y, z [m], rx, ry, rz [rad, rotation vector]).
using UrPose = Eigen::Matrix<double, 6, 1>;

/// base_T_tool [mm] from a UR pose vector (x, y, z [m], rx, ry, rz [rad, axis-angle vector]).
/// Any |r| is accepted (r and r * (1 - 2 pi / |r|) give the same rotation).
/// Throws InvalidArgument naming the component if one is not finite.
inline Eigen::Isometry3d fromUrPose(const UrPose& x_m_rotvec) {
  static const char* const kNames[6] = {"x [m]",    "y [m]",    "z [m]",
                                        "rx [rad]", "ry [rad]", "rz [rad]"};
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(x_m_rotvec(i))) {
      throw InvalidArgument("UR pose component " + std::string(kNames[i]) + " is " +
                            std::to_string(x_m_rotvec(i)) +
                            "; a pose vector needs six finite numbers (x, y, z, rx, ry, rz)");
    }
  }
  Eigen::Isometry3d base_T_tool = Eigen::Isometry3d::Identity();
  base_T_tool.linear() = so3::exp(x_m_rotvec.tail<3>());
  base_T_tool.translation() = 1000.0 * x_m_rotvec.head<3>();
  return base_T_tool;
}

/// UR pose vector (x, y, z [m], rx, ry, rz [rad]) of base_T_tool [mm], as a controller would
/// report it: |r| <= pi. At exactly pi the sign of r is unspecified (both are correct).
/// Throws InvalidArgument if the transform has a non-finite entry.
inline UrPose toUrPose(const Eigen::Isometry3d& base_T_tool_mm) {
  if (!base_T_tool_mm.matrix().allFinite()) {
    throw InvalidArgument(
        "toUrPose: base_T_tool has a non-finite entry; cannot convert it to a "
        "UR pose vector");
  }
  UrPose x;
  x << base_T_tool_mm.translation() / 1000.0, so3::log(base_T_tool_mm.linear());
  return x;
}

}  // namespace aecal
