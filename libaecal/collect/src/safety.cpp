#include "aecal/collect/safety.hpp"

#include <cmath>

#include <fmt/format.h>

namespace aecal::collect {

void SafetyLimits::validate() const {
  for (int k = 0; k < 3; ++k) {
    if (!(box_min_base[k] < box_max_base[k]))
      throw InvalidArgument(
          fmt::format("workspace box: min[{}] = {} mm must be below max[{}] = {} mm", k,
                      box_min_base[k], k, box_max_base[k]));
  }
  if (!(max_speed_mm_per_s > 0) || !(max_accel_mm_per_s2 > 0) ||
      !(max_angular_speed_rad_per_s > 0) || !(max_move_mm > 0) || !(max_move_rad > 0))
    throw InvalidArgument(
        fmt::format("safety limits must be > 0 (max_speed_mm_per_s={}, max_accel_mm_per_s2={}, "
                    "max_angular_speed_rad_per_s={}, max_move_mm={}, max_move_rad={})",
                    max_speed_mm_per_s, max_accel_mm_per_s2, max_angular_speed_rad_per_s,
                    max_move_mm, max_move_rad));
}

void checkMove(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to, const MoveLimits& limits,
               const SafetyLimits& safety) {
  const Eigen::Vector3d t = to.translation();
  const char* axes = "xyz";
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(t[k]))
      throw MoveRefused(
          "refused to send a move to a non-finite pose: the plan is broken "
          "(check the taught poses and the X estimate)");
    if (t[k] < safety.box_min_base[k] || t[k] > safety.box_max_base[k]) {
      throw MoveRefused(fmt::format(
          "refused to send a move to tooltip ({:.1f}, {:.1f}, {:.1f}) mm: outside the workspace "
          "box along base {} ({:.1f} not in [{:.1f}, {:.1f}] mm). Nothing moved. Re-teach O "
          "nearer the middle of the workspace, use a protocol with smaller rotations, or widen "
          "the box (--workspace)",
          t.x(), t.y(), t.z(), axes[k], t[k], safety.box_min_base[k], safety.box_max_base[k]));
    }
  }
  if (limits.speed_mm_per_s > safety.max_speed_mm_per_s ||
      limits.accel_mm_per_s2 > safety.max_accel_mm_per_s2 ||
      limits.angular_speed_rad_per_s > safety.max_angular_speed_rad_per_s ||
      !(limits.speed_mm_per_s > 0) || !(limits.accel_mm_per_s2 > 0) ||
      !(limits.angular_speed_rad_per_s > 0)) {
    throw MoveRefused(fmt::format(
        "refused to send a move at {:.1f} mm/s, {:.1f} mm/s^2, {:.3f} rad/s: the ceilings are "
        "{:.1f} mm/s, {:.1f} mm/s^2, {:.3f} rad/s (and every limit must be > 0). Nothing moved. "
        "Lower the move speed or raise the ceiling",
        limits.speed_mm_per_s, limits.accel_mm_per_s2, limits.angular_speed_rad_per_s,
        safety.max_speed_mm_per_s, safety.max_accel_mm_per_s2, safety.max_angular_speed_rad_per_s));
  }
  const double dist = (to.translation() - from.translation()).norm();
  const double angle = Eigen::AngleAxisd(from.linear().transpose() * to.linear()).angle();
  if (dist > safety.max_move_mm || angle > safety.max_move_rad) {
    throw MoveRefused(fmt::format(
        "refused to send a move of {:.1f} mm and {:.1f} deg: a single move may be at most "
        "{:.1f} mm and {:.1f} deg. Nothing moved. The plan is far from where the arm is: check "
        "the taught poses and the probe offset",
        dist, angle * 180.0 / M_PI, safety.max_move_mm, safety.max_move_rad * 180.0 / M_PI));
  }
}

GuardedRobot::GuardedRobot(Robot& robot, SafetyLimits safety)
    : robot_(robot), safety_(std::move(safety)) {
  safety_.validate();
}

void GuardedRobot::moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
                          std::chrono::milliseconds timeout) {
  try {
    checkMove(robot_.pose(), base_T_tool, limits, safety_);
  } catch (const MoveRefused&) {
    ++refusals_;
    throw;
  }
  robot_.moveTo(base_T_tool, limits, timeout);
}

}  // namespace aecal::collect
