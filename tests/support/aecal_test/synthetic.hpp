#pragma once
/// \file
/// A small synthetic data generator for unit tests and benchmarks (not the simulator: no
/// physics, no robot). Poses look at a fixed AE point P from random directions within a cone,
/// with the AE at random image positions, and optional Gaussian noise on p and on B.
/// Deterministic for a given seed.

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Geometry>

#include "aecal/core/dataset.hpp"

namespace aecal::test {

struct SyntheticOptions {
  int count = 50;
  std::uint64_t seed = 1;
  double max_angle_rad = 0.5236;            ///< image tilt about each image axis, uniform in +-
  double x_range_mm = 15.0;                 ///< AE lateral position uniform in +-
  double z_min_mm = 10.0, z_max_mm = 35.0;  ///< AE depth uniform in range
  double sigma_lateral_mm = 0.0;            ///< noise on p.x
  double sigma_elevational_mm = 0.0;        ///< noise on p.y (off mid-plane) -- kept in P, not p
  double sigma_axial_mm = 0.0;              ///< noise on p.z
  double sigma_pose_mm = 0.0;               ///< noise on B's translation
  double sigma_pose_rad = 0.0;              ///< noise on B's rotation (random axis)
};

/// A non-trivial "true" X: rotated by well over 90 degrees, offset ~100 mm along the tool axis.
inline Eigen::Isometry3d syntheticTrueX() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      (Eigen::AngleAxisd(2.3, Eigen::Vector3d(0.3, -0.5, 0.8).normalized())).toRotationMatrix();
  X.translation() = Eigen::Vector3d(4.0, -7.5, 102.0);
  return X;
}

inline Eigen::Vector3d syntheticTrueP() { return {420.0, -130.0, 80.0}; }

/// Rotation exp([w]x) through Eigen (kept independent of the library's own se3.hpp on purpose,
/// so tests of se3 do not test it against itself).
inline Eigen::Matrix3d axisAngle(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

/// Data set with truth: B_i X_true p_i = P_true exactly before noise is added.
inline Dataset makeSynthetic(const SyntheticOptions& o,
                             const Eigen::Isometry3d& X = syntheticTrueX(),
                             const Eigen::Vector3d& P = syntheticTrueP()) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  // Nominal image orientation in base: image z (depth) points down (-z base), x along base x.
  Eigen::Matrix3d R0;
  R0 << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  Dataset d;
  d.provenance = "aecal::test::makeSynthetic seed " + std::to_string(o.seed);
  d.truth = GroundTruth{X, P, 0.0};
  for (int i = 0; i < o.count; ++i) {
    const Eigen::Vector3d p(o.x_range_mm * u(rng), 0.0,
                            o.z_min_mm + (o.z_max_mm - o.z_min_mm) * 0.5 * (u(rng) + 1.0));
    const Eigen::Matrix3d R_img =
        R0 * axisAngle(o.max_angle_rad * Eigen::Vector3d(u(rng), u(rng), u(rng)));
    Eigen::Isometry3d base_T_image = Eigen::Isometry3d::Identity();
    base_T_image.linear() = R_img;
    // The AE may sit slightly off the mid-plane (elevational error): it is still at P in base,
    // but the image reports y = 0.
    const Eigen::Vector3d p_true(p.x(), o.sigma_elevational_mm * n01(rng), p.z());
    base_T_image.translation() = P - R_img * p_true;
    Observation ob;
    ob.base_T_tool = base_T_image * X.inverse();
    ob.p_image =
        p + Eigen::Vector3d(o.sigma_lateral_mm * n01(rng), 0.0, o.sigma_axial_mm * n01(rng));
    if (o.sigma_pose_mm > 0 || o.sigma_pose_rad > 0) {
      Eigen::Isometry3d noise = Eigen::Isometry3d::Identity();
      noise.linear() = axisAngle(o.sigma_pose_rad * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
      noise.translation() = o.sigma_pose_mm * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      ob.base_T_tool = ob.base_T_tool * noise;
    }
    ob.time_s = i;
    d.observations.push_back(ob);
  }
  return d;
}

}  // namespace aecal::test
