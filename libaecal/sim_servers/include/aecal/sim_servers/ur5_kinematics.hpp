#pragma once
/// \file
/// UR5 joint kinematics for the simulated controller's `actual_q`: forward kinematics from UR's
/// published Denavit-Hartenberg parameters and the closed-form inverse (up to 8 solutions).
///
/// Frames: `base` is the controller's base frame (the one actual_TCP_pose is given in) and
/// `flange` the tool flange (tool0); the simulator has no TCP offset, so its tool pose is the
/// flange pose. Units: mm and rad, as in the rest of the library.
///
/// DH (UR5, CB3 and e-Series): d = [89.159, 0, 0, 109.15, 94.65, 82.3] mm,
/// a = [0, -425, -392.25, 0, 0, 0] mm, alpha = [pi/2, 0, 0, pi/2, -pi/2, 0];
/// base_T_flange = prod_i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

namespace aecal::sim_servers {

/// UR's DH table of the UR5 (see file comment): d and a [mm], alpha [rad].
inline constexpr std::array<double, 6> kUr5DhD = {89.159, 0.0, 0.0, 109.15, 94.65, 82.3};
inline constexpr std::array<double, 6> kUr5DhA = {0.0, -425.0, -392.25, 0.0, 0.0, 0.0};
inline constexpr std::array<double, 6> kUr5DhAlpha = {
    1.5707963267948966, 0.0, 0.0, 1.5707963267948966, -1.5707963267948966, 0.0};

/// Joint positions q1..q6 [rad] (base, shoulder, elbow, wrist 1-3).
using Ur5Joints = std::array<double, 6>;

/// base_T_flange [mm] of joint positions `q` (see file comment for the DH table).
Eigen::Isometry3d ur5Forward(const Ur5Joints& q);

/// Every joint solution of `base_T_flange` [mm], angles in (-pi, pi]: up to 8 (shoulder left /
/// right x wrist up / down x elbow up / down); empty when the pose is out of reach. At a wrist
/// singularity (q5 = 0 or pi, where only q4 + q6 or q4 - q6 is determined) q6 = `q6_hint`.
/// Each solution satisfies ur5Forward(q) = base_T_flange to ~1e-9 mm away from singularities.
std::vector<Ur5Joints> ur5Inverse(const Eigen::Isometry3d& base_T_flange, double q6_hint = 0.0);

/// The solution of ur5Inverse closest to `q_ref` (sum of squared joint differences), each angle
/// shifted by a multiple of 2 pi to lie within pi of its reference (UR joints turn +-2 pi);
/// nullopt when the pose is out of reach.
std::optional<Ur5Joints> ur5InverseNearest(const Eigen::Isometry3d& base_T_flange,
                                           const Ur5Joints& q_ref);

}  // namespace aecal::sim_servers
