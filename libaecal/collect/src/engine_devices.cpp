// The collection engine's devices (engine_devices.hpp): faults to Pauses, pose averaging and
// reading validation.
#include "engine_devices.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "aecal/core/closed_form.hpp"  // detail::projectToSO3
#include "aecal/core/error.hpp"
#include "aecal/core/localisation.hpp"

namespace aecal::collect::detail {

EngineDevices::EngineDevices(Robot& robot, AeSensor& ae, const CollectOptions& options)
    : robot_(robot, options.safety), ae_(ae), opt_(options) {}

void EngineDevices::checkStop() {
  if (stop_flag_ && stop_flag_->load()) {
    robot_.stop();
    throw Pause{Status::Interrupted, "interrupted by the user (Ctrl-C); the robot was stopped",
                "continue with --resume"};
  }
}

void EngineDevices::robotFault(const std::exception& e, bool during_move) {
  RobotState state = RobotState::Disconnected;
  try {
    state = robot_.state();
  } catch (...) {
  }
  const std::string what = fmt::format("{}: {}", robot_.name(), e.what());
  if (dynamic_cast<const MoveRefused*>(&e))
    throw Pause{Status::MoveRefused, e.what(),
                "fix the plan (taught poses, protocol or --workspace), then resume"};
  if (state == RobotState::ProtectiveStop || state == RobotState::EmergencyStop ||
      dynamic_cast<const RobotStopError*>(&e))
    throw Pause{Status::ProtectiveStop, what,
                "make sure nothing is in the way, unlock the protective stop on the teach "
                "pendant (or release the e-stop), then resume"};
  if (dynamic_cast<const TimeoutError*>(&e) && during_move)
    throw Pause{Status::RobotTimeout, what,
                "check the controller (speed slider, program state), then resume"};
  throw Pause{Status::ConnectionLost, what,
              "check the robot's network cable and that the controller is in remote control, "
              "then resume"};
}

void EngineDevices::ensureReady() {
  RobotState s;
  try {
    s = robot_.state();
  } catch (const Error& e) {
    robotFault(e, false);
  }
  if (s == RobotState::ProtectiveStop || s == RobotState::EmergencyStop)
    throw Pause{Status::ProtectiveStop,
                fmt::format("{} is in {}", robot_.name(), aecal::toString(s)),
                "make sure nothing is in the way, unlock the protective stop on the teach "
                "pendant (or release the e-stop), then resume"};
  if (s == RobotState::Disconnected)
    throw Pause{Status::ConnectionLost, fmt::format("{} is disconnected", robot_.name()),
                "check the robot's network cable and that the controller is in remote "
                "control, then resume"};
}

void EngineDevices::move(const Eigen::Isometry3d& base_T_tool) {
  checkStop();
  ensureReady();
  try {
    robot_.moveTo(base_T_tool, opt_.move, opt_.move_timeout);
  } catch (const Error& e) {
    robot_.stop();
    robotFault(e, true);
  }
}

void EngineDevices::startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) {
  checkStop();
  ensureReady();
  try {
    robot_.startMove(base_T_tool, limits);
  } catch (const Error& e) {
    robot_.stop();
    robotFault(e, true);
  }
}

void EngineDevices::moveArriving(const Eigen::Isometry3d& base_T_tool, Clock& clock) {
  startMove(base_T_tool, opt_.move);
  const double t0 = clock.nowS();
  const double timeout_s = std::chrono::duration<double>(opt_.move_timeout).count();
  // Polled from the start, not after the motion's least duration on `clock`: a controller
  // whose time runs faster than the host's (aecal-sim --time-scale) ends the move sooner than
  // that, and waiting it out cost a scaled run more than the settle the blend saves.
  // Ended, and where it was sent: the sweep after it starts from there, so it must not begin
  // from anywhere else (a controller that reports no move before its program runs, a move
  // ended short).
  double off_mm = 0, off_deg = 0;
  for (;;) {
    if (!moveInProgress()) {
      ensureReady();  // a protective stop or a lost connection ended the move
      const Eigen::Isometry3d p = pose();
      off_mm = (p.translation() - base_T_tool.translation()).norm();
      off_deg =
          Eigen::AngleAxisd(p.linear().transpose() * base_T_tool.linear()).angle() * 180.0 / M_PI;
      if (off_mm <= kArrivedMm && off_deg <= kArrivedDeg) return;
    }
    checkStop();
    if (clock.nowS() - t0 > timeout_s) {
      robot_.stop();
      throw Pause{
          Status::RobotTimeout,
          fmt::format("{}: the move to ({:.1f}, {:.1f}, {:.1f}) mm did not end there "
                      "within {:.1f} s (the arm was {:.2f} mm and {:.2f} deg from it "
                      "when last at rest)",
                      robot_.name(), base_T_tool.translation().x(), base_T_tool.translation().y(),
                      base_T_tool.translation().z(), timeout_s, off_mm, off_deg),
          "check the controller (speed slider, program state), then resume"};
    }
    clock.sleepForS(kPollS);
  }
}

bool EngineDevices::moveInProgress() {
  try {
    return robot_.moveInProgress();
  } catch (const Error& e) {
    // A sweep's move that outlives its deadline is a robot timeout, as in move().
    robot_.stop();
    robotFault(e, true);
  }
}

Eigen::Isometry3d EngineDevices::pose() {
  try {
    return robot_.pose();
  } catch (const Error& e) {
    robotFault(e, false);
  }
}

void EngineDevices::noteFramePeriod(double dt_s) {
  frame_periods_.push_back(dt_s);
  if (frame_periods_.size() > kFramePeriods) frame_periods_.erase(frame_periods_.begin());
}

double EngineDevices::framePeriodS() const {
  if (frame_periods_.size() < 3) return 1.0 / 30.0;
  std::vector<double> p = frame_periods_;
  std::nth_element(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(p.size() / 2), p.end());
  return p[p.size() / 2];
}

std::optional<Eigen::Isometry3d> EngineDevices::poseAt(double t_s) {
  try {
    return robot_.poseAt(t_s);
  } catch (const Error& e) {
    robotFault(e, false);
  }
}

Eigen::Isometry3d EngineDevices::averagedPose() {
  const int n = std::max(1, opt_.pose_samples);
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Isometry3d p = pose();
    t += p.translation() / n;
    R += p.linear() / n;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = aecal::detail::projectToSO3(R);  // the chordal mean
  T.translation() = t;
  return T;
}

AeReading EngineDevices::readValid() {
  for (int attempt = 0; attempt < opt_.max_invalid_readings; ++attempt) {
    checkStop();
    AeReading r;
    try {
      r = ae_.read(opt_.read_timeout);
    } catch (const Error& e) {
      throw Pause{Status::AeSilent, fmt::format("{}: {}", ae_.name(), e.what()),
                  "plug the AE board back in if it came loose, check its USB/serial cable, "
                  "its power and the US machine's trigger out; if it comes back under another "
                  "name (ls /dev/serial/by-id/), add --ae DEVICE to the command below"};
    }
    if (r.ntotal > 0 && r.es >= 1 && r.es <= r.ntotal && r.dly_samples >= 0 && r.tc >= 0 &&
        std::isfinite(r.dly_samples)) {
      // Before any reading is used: a wrong probe would scale every observation.
      if (const std::string why = elementCountMismatch(r, opt_.probe); !why.empty())
        throw Pause{Status::ProbeMismatch, fmt::format("{}: {}", ae_.name(), why),
                    kProbeMismatchAdvice};
      return r;
    }
  }
  throw Pause{Status::AeSilent,
              fmt::format("{} sent {} malformed readings in a row (ES outside [1, ntotal], "
                          "negative DLY or TC)",
                          ae_.name(), opt_.max_invalid_readings),
              "check the AE board's serial settings (baud rate) and cable, then resume"};
}

}  // namespace aecal::collect::detail
