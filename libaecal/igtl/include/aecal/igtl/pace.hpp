#pragma once
/// \file
/// Pacing a simulated run for the live view (`aecal collect --sim --pace real|N`, docs/
/// user-guide.md "Live view in 3D Slicer"): a simulated collection runs its minute of robot
/// time in a fraction of a wall second, over before a viewer sees it. Pacer holds the caller
/// back until wall time has caught up with the simulated clock divided by a speed-up, so the
/// viewer sees the probe move at real speed (speed 1) or N times it. It only waits: the
/// simulated clock, and so the run, is the same paced or not.

#include <chrono>
#include <string>
#include <thread>

#include <Eigen/Geometry>

#include "aecal/core/devices.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/forwarding_ae.hpp"
#include "aecal/core/forwarding_robot.hpp"

namespace aecal::igtl {

/// Waits until wall time since construction >= simulated time since construction / speed.
class Pacer {
 public:
  /// `clock` (the simulated one) must outlive this object; `speed` > 0 (1: real time).
  Pacer(const Clock& clock, double speed) : clock_(clock), speed_(speed), sim0_(clock.nowS()) {
    if (!(speed > 0) || !(speed < 1e12))
      throw InvalidArgument("pacing speed-up " + std::to_string(speed) +
                            " must be a positive number (1: real time)");
  }
  /// Sleeps until the wall clock has caught up with the simulated one; returns at once when
  /// it already has (a slow machine is never asked to go faster than it can).
  void pace() const {
    const double sim_s = (clock_.nowS() - sim0_) / speed_;
    const auto due = wall0_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(sim_s));
    if (due > std::chrono::steady_clock::now()) std::this_thread::sleep_until(due);
  }
  double speed() const { return speed_; }

 private:
  const Clock& clock_;
  double speed_;
  double sim0_;
  std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
};

/// A Robot decorator that paces after every call that lets simulated time pass (pose reads
/// and moves): forwards unchanged, so the run is the same as without it.
class PacedRobot final : public ForwardingRobot {
 public:
  /// Both must outlive this object.
  PacedRobot(Robot& robot, const Pacer& pacer) : ForwardingRobot(robot), pacer_(pacer) {}
  Eigen::Isometry3d pose() override {
    pacer_.pace();  // before the read: the pose shown is the one at this simulated time
    return robot_.pose();
  }
  void moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
              std::chrono::milliseconds timeout) override {
    robot_.moveTo(base_T_tool, limits, timeout);
    pacer_.pace();  // the move's duration, in wall time
  }
  bool startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) override {
    const bool ok = robot_.startMove(base_T_tool, limits);
    pacer_.pace();  // the program start
    return ok;
  }

 private:
  const Pacer& pacer_;
};

/// An AeSensor decorator that paces after every reading (a simulated frame is 1/frame rate of
/// simulated time): forwards the rest unchanged, the sensitivity calls included (before it did
/// not, and a paced run's `--ae-sensitivity auto` or `fixed:L` saw a board without the command).
class PacedAe final : public ForwardingAe {
 public:
  /// Both must outlive this object.
  PacedAe(AeSensor& ae, const Pacer& pacer) : ForwardingAe(ae), pacer_(pacer) {}
  AeReading read(std::chrono::milliseconds timeout) override {
    AeReading r = ae_.read(timeout);
    pacer_.pace();
    return r;
  }

 private:
  const Pacer& pacer_;
};

}  // namespace aecal::igtl
