#include "aecal/collect/planner.hpp"

#include "aecal/core/motion.hpp"

namespace aecal::collect {

Eigen::Isometry3d planTargetPose(const PlanningFrame& f, const ProtocolTarget& target) {
  const Eigen::Vector3d p_curr =
      (f.base_T_tool_origin * f.tool_T_image).inverse() * f.P_base;  // AE in the origin image
  const Eigen::Isometry3d rotated =
      rotateImageAboutPoint(f.base_T_tool_origin, f.tool_T_image, p_curr, target.rotation_rad);
  // The estimate puts the AE at p_curr in the rotated image too; bring it to P_d on the plane.
  const Eigen::Vector3d p_desired(target.ae_xz_mm.x(), 0.0, target.ae_xz_mm.y());
  return translateImage(rotated, f.tool_T_image, p_curr - p_desired);
}

Eigen::Isometry3d searchStartPose(const Eigen::Isometry3d& base_T_tool_goal,
                                  const Eigen::Isometry3d& tool_T_image, double gap_mm) {
  return translateImage(base_T_tool_goal, tool_T_image, Eigen::Vector3d(0.0, -gap_mm, 0.0));
}

}  // namespace aecal::collect
