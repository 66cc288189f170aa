#include "aecal/collect/planner.hpp"

#include <algorithm>

#include <fmt/format.h>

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

namespace {
Eigen::Matrix3d rotationOf(const ProtocolTarget& t) {
  const Eigen::Vector3d w = t.rotation_rad;
  return w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                      : Eigen::Matrix3d::Identity();
}
}  // namespace

std::vector<std::size_t> nearestOrientationOrder(const Protocol& protocol,
                                                 const std::vector<std::size_t>& targets,
                                                 std::optional<std::size_t> from) {
  std::vector<std::size_t> order;
  std::vector<bool> used(targets.size(), false);
  Eigen::Matrix3d R_last =
      from ? rotationOf(protocol.targets.at(*from)) : Eigen::Matrix3d::Identity();
  for (std::size_t step = 0; step < targets.size(); ++step) {
    std::size_t best = targets.size();
    double best_angle = 0;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      if (used[i]) continue;
      const double a =
          Eigen::AngleAxisd(R_last.transpose() * rotationOf(protocol.targets.at(targets[i])))
              .angle();
      if (best == targets.size() || a < best_angle - 1e-9) {
        best = i;
        best_angle = a;
      }
    }
    used[best] = true;
    order.push_back(targets[best]);
    R_last = rotationOf(protocol.targets[targets[best]]);
  }
  return order;
}

std::vector<std::size_t> protocolVisitOrder(const Protocol& protocol, std::size_t fixed_targets,
                                            bool reorder) {
  std::vector<std::size_t> order;
  const std::size_t n = std::min(fixed_targets, protocol.targets.size());
  for (std::size_t k = 0; k < n; ++k) order.push_back(k);
  if (!reorder) return order;
  return nearestOrientationOrder(protocol, order);
}

std::vector<UnreachableTarget> unreachableTargets(const Protocol& protocol, double max_move_rad,
                                                  bool reorder, const std::vector<int>& skipped) {
  std::vector<UnreachableTarget> bad;
  Eigen::Matrix3d R_last = Eigen::Matrix3d::Identity();
  std::string from = "the origin";
  for (const std::size_t k : protocolVisitOrder(protocol, protocol.targets.size(), reorder)) {
    if (std::find(skipped.begin(), skipped.end(), static_cast<int>(k)) != skipped.end()) continue;
    const ProtocolTarget& t = protocol.targets[k];
    const Eigen::Matrix3d R = rotationOf(t);
    const double step = Eigen::AngleAxisd(R_last.transpose() * R).angle();
    if (step > max_move_rad) {
      bad.push_back({k, step, from});
      continue;  // the robot stays where it was
    }
    R_last = R;
    from = t.label.empty() ? fmt::format("target {}", k + 1)
                           : fmt::format("target {} ({})", k + 1, t.label);
  }
  return bad;
}

}  // namespace aecal::collect
