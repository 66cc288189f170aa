#pragma once
// Temporary stand-ins for core/localisation.hpp and core/motion.hpp (helper core-math) until
// they land; same names and formulas as the contract. Private to aecal::collect.
#if __has_include("aecal/core/localisation.hpp") && __has_include("aecal/core/motion.hpp")
#include "aecal/core/localisation.hpp"
#include "aecal/core/motion.hpp"
#else
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/core/error.hpp"
#include "aecal/core/probe.hpp"

namespace aecal {

inline Eigen::Vector3d localise(const AeReading& r, const ProbeGeometry& g) {
  if (r.ntotal <= 0) throw InvalidArgument("AeReading.ntotal must be > 0");
  if (r.es < 1 || r.es > r.ntotal) throw InvalidArgument("AeReading.es outside [1, ntotal]");
  if (r.dly_samples < 0) throw InvalidArgument("AeReading.dly_samples must be >= 0");
  const double x = g.aperture_mm * (r.es - (r.ntotal + 1) / 2.0) / r.ntotal;
  const double z = 1000.0 * r.dly_samples * g.sos_m_per_s / g.sampling_rate_hz;
  return {x, 0.0, z};
}

struct TaughtFrame {
  Eigen::Isometry3d tool_T_image = Eigen::Isometry3d::Identity();
  bool right_handed = true;
  bool z_points_down = true;
  std::vector<std::string> warnings;
};

inline TaughtFrame initialEstimateFromTaught(const Eigen::Isometry3d& base_T_tool_O,
                                             const Eigen::Vector3d& base_t_Px,
                                             const Eigen::Vector3d& base_t_Py,
                                             const Eigen::Vector3d& tool_t_image_offset,
                                             const Eigen::Vector3d& base_up) {
  const Eigen::Vector3d o = base_T_tool_O.translation();
  const Eigen::Vector3d dx = base_t_Px - o, dy0 = base_t_Py - o;
  if (dx.norm() < 1.0 || dy0.norm() < 1.0)
    throw InvalidArgument("taught Px or Py is less than 1 mm from O");
  const Eigen::Vector3d x = dx.normalized();
  Eigen::Vector3d y = dy0 - x.dot(dy0) * x;
  if (y.norm() < 1e-3 * dy0.norm()) throw InvalidArgument("taught Px - O and Py - O are parallel");
  y.normalize();
  const Eigen::Vector3d z = x.cross(y);
  Eigen::Matrix3d R;
  R << x, y, z;
  TaughtFrame f;
  f.tool_T_image.linear() = base_T_tool_O.linear().transpose() * R;
  f.tool_T_image.translation() = tool_t_image_offset;
  f.z_points_down = z.dot(base_up) < 0;
  if (!f.z_points_down) f.warnings.push_back("taught image z points up");
  return f;
}

}  // namespace aecal
#endif
