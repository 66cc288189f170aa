#pragma once
/// \file
/// A Robot that forwards every call to another: the base of the decorators that observe or
/// change a few calls and pass the rest through unchanged (the live view's PublishingRobot, the
/// pacer's PacedRobot, collect's GuardedRobot). Each overrides only what it adds, so a call the
/// Robot interface gains is forwarded by all of them at once.

#include <chrono>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "aecal/core/devices.hpp"

namespace aecal {

class ForwardingRobot : public Robot {
 public:
  /// `robot` must outlive this object.
  explicit ForwardingRobot(Robot& robot) : robot_(robot) {}

  Eigen::Isometry3d pose() override { return robot_.pose(); }
  void moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
              std::chrono::milliseconds timeout) override {
    robot_.moveTo(base_T_tool, limits, timeout);
  }
  bool startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) override {
    return robot_.startMove(base_T_tool, limits);
  }
  bool supportsStartMove() const override { return robot_.supportsStartMove(); }
  bool moveInProgress() override { return robot_.moveInProgress(); }
  std::optional<Eigen::Isometry3d> poseAt(double t_s) override { return robot_.poseAt(t_s); }
  void stop() noexcept override { robot_.stop(); }
  RobotState state() override { return robot_.state(); }
  /// The wrapped robot's name (messages name the real device).
  std::string name() const override { return robot_.name(); }

 protected:
  Robot& robot_;  ///< the wrapped robot
};

}  // namespace aecal
