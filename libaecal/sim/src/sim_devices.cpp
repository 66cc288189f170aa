// The simulated devices, SimRobot and SimAeSensor, on the shared WorldState (docs/simulator.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include <fmt/format.h>

#include "aecal/core/error.hpp"
#include "aecal/sim/world.hpp"
#include "world_state.hpp"

namespace aecal::sim {

// ------------------------------------------------------------------------------------------
// SimRobot

Eigen::Isometry3d SimRobot::pose() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  if (s.state == RobotState::Disconnected) {
    throw ConnectionError(fmt::format(
        "sim UR5: no stream from the controller since t = {:.3f} s (connection lost); check the "
        "network and reconnect",
        s.state_since));
  }
  Eigen::Isometry3d reported = s.truePose();
  const Eigen::Vector3d dt = s.cfg.robot.pose_noise_mm * s.gauss3();
  const Eigen::Vector3d dr = s.cfg.robot.pose_noise_deg * kDegToRad * s.gauss3();
  reported.translation() += dt;
  reported.linear() = reported.linear() * rotationFromVector(dr);
  return reported;
}

double SimRobot::motionTimeS(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  const Eigen::Isometry3d from = s.truePose();
  const double d = (base_T_tool.translation() - from.translation()).norm();
  const double angle = Eigen::AngleAxisd(from.linear().transpose() * base_T_tool.linear()).angle();
  const TrapezoidProfile lin{d, limits.speed_mm_per_s, limits.accel_mm_per_s2};
  const TrapezoidProfile rot{angle, limits.angular_speed_rad_per_s,
                             s.cfg.robot.angular_accel_deg_per_s2 * kDegToRad};
  return std::max(lin.durationS(), rot.durationS());
}

bool SimRobot::inWorkspace(const Eigen::Isometry3d& base_T_tool, std::string* why) const {
  const RobotConfig& r = world_.s_->cfg.robot;
  const Eigen::Vector3d t = base_T_tool.translation();
  const double reach = (t - r.reach_center_base).norm();
  if (!(reach <= r.reach_mm)) {
    if (why) {
      *why = fmt::format("{} is {:.1f} mm from the reach centre, beyond the {:.0f} mm reach sphere",
                         mm3(t), reach, r.reach_mm);
    }
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    if (!(t[i] >= r.box_min_base[i] && t[i] <= r.box_max_base[i])) {
      if (why) {
        *why = fmt::format("{} is outside the user box {} .. {} on axis {}", mm3(t),
                           mm3(r.box_min_base), mm3(r.box_max_base), "xyz"[i]);
      }
      return false;
    }
  }
  return true;
}

void SimRobot::beginMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  if (s.state == RobotState::Disconnected) {
    throw ConnectionError(
        fmt::format("sim UR5: cannot move, the controller connection is lost (since t = {:.3f} s); "
                    "reconnect first",
                    s.state_since));
  }
  if (s.state == RobotState::ProtectiveStop) {
    throw RobotStopError(fmt::format(
        "sim UR5: cannot move, the arm is in protective stop (since t = {:.3f} s); unlock it on "
        "the pendant (SimRobot::unlockProtectiveStop) and retry",
        s.state_since));
  }
  if (!(limits.speed_mm_per_s > 0.0 && limits.accel_mm_per_s2 > 0.0 &&
        limits.angular_speed_rad_per_s > 0.0)) {
    throw InvalidArgument(fmt::format(
        "sim UR5: move limits must be > 0, got speed {} mm/s, accel {} mm/s^2, angular speed {} "
        "rad/s",
        limits.speed_mm_per_s, limits.accel_mm_per_s2, limits.angular_speed_rad_per_s));
  }
  std::string why;
  if (!inWorkspace(base_T_tool, &why)) {
    s.halt();
    s.setState(RobotState::ProtectiveStop);
    throw RobotStopError(
        "sim UR5: move refused, target " + why +
        "; the controller is in protective stop: unlock it and command a pose inside the "
        "workspace (robot.reach_mm, robot.box_min_base/box_max_base)");
  }
  // Executed target: within the repeatability of the commanded one (uniform in a ball).
  Eigen::Isometry3d executed = base_T_tool;
  const double r = s.cfg.robot.repeatability_mm * std::cbrt(s.uniform());
  executed.translation() += r * s.unitVector();
  const double a = s.cfg.robot.repeatability_deg * kDegToRad * s.uniform();
  executed.linear() = executed.linear() * rotationFromVector(a * s.unitVector());

  Segment seg;
  seg.from = s.truePose();
  seg.to = executed;
  seg.t0 = s.now;
  const double d = (seg.to.translation() - seg.from.translation()).norm();
  const double angle = Eigen::AngleAxisd(seg.from.linear().transpose() * seg.to.linear()).angle();
  const TrapezoidProfile lin{d, limits.speed_mm_per_s, limits.accel_mm_per_s2};
  const TrapezoidProfile rot{angle, limits.angular_speed_rad_per_s,
                             s.cfg.robot.angular_accel_deg_per_s2 * kDegToRad};
  seg.profile = lin.durationS() >= rot.durationS() ? lin : rot;
  const std::uint64_t index = s.moves++;
  seg.time_scale = s.slowFactor(index);
  s.commanded = base_T_tool;
  s.segment = seg;
  const double duration = seg.endS() - seg.t0;
  for (const Fault& f : s.faults) {
    if (!activeByCount(f, index)) continue;
    if (f.kind == FaultKind::ProtectiveStop) {
      s.schedule(seg.t0 + f.at_fraction * duration, RobotEvent::Kind::ProtectiveStop);
    } else if (f.kind == FaultKind::ConnectionLoss) {
      s.schedule(seg.t0 + f.at_fraction * duration, RobotEvent::Kind::ConnectionLoss, f.duration_s);
    }
  }
  s.setTime(s.now);  // a zero-length move completes at once
}

namespace {

[[noreturn]] void throwInterrupted(WorldState& s, const Eigen::Isometry3d& base_T_tool) {
  s.interrupted = false;
  if (s.state == RobotState::Disconnected) {
    throw ConnectionError(fmt::format(
        "sim UR5: controller connection lost at t = {:.3f} s during the move to {}; the arm "
        "stopped; reconnect and retry",
        s.now, mm3(base_T_tool.translation())));
  }
  throw RobotStopError(fmt::format(
      "sim UR5: protective stop at t = {:.3f} s during the move to {}; the arm stopped at {}; "
      "unlock it (SimRobot::unlockProtectiveStop) and retry",
      s.now, mm3(base_T_tool.translation()), mm3(s.pose_rest.translation())));
}

/// The controller receiving and starting a one-move program: robot.program_start_s passes
/// (docs/simulator.md "Timing"), the arm still; a fault striking meanwhile ends it.
void programStart(WorldState& s, const Eigen::Isometry3d& base_T_tool, double deadline) {
  if (s.cfg.robot.program_start_s <= 0.0 || s.state != RobotState::Ready) return;
  s.interrupted = false;
  s.advanceTo(std::min(s.now + s.cfg.robot.program_start_s, deadline), /*stop_on_interrupt=*/true);
  if (s.interrupted) throwInterrupted(s, base_T_tool);
}

}  // namespace

bool SimRobot::startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  // A move the controller refuses (workspace, state) is refused at once, without a start.
  if (inWorkspace(base_T_tool))
    programStart(s, base_T_tool, std::numeric_limits<double>::infinity());
  beginMove(base_T_tool, limits);
  return true;
}

void SimRobot::moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
                      std::chrono::milliseconds timeout) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  const double start = s.now;
  const double deadline = start + static_cast<double>(timeout.count()) / 1000.0;
  if (inWorkspace(base_T_tool)) programStart(s, base_T_tool, deadline);
  beginMove(base_T_tool, limits);
  s.interrupted = false;
  const double motion_end = s.segment ? s.segment->endS() : s.now;
  const double settled = motion_end + s.cfg.robot.settle_s;
  s.advanceTo(std::min(settled, deadline), /*stop_on_interrupt=*/true);
  if (s.interrupted) throwInterrupted(s, base_T_tool);
  if (s.now < settled) {
    s.halt();
    throw TimeoutError(fmt::format(
        "sim UR5: the move to {} needs {:.2f} s (program start {:.2f} s + motion {:.2f} s + "
        "settle {:.2f} s) but the timeout is {:.2f} s; the arm was stopped. Raise the timeout or "
        "the speed, or check for a slow controller",
        mm3(base_T_tool.translation()), settled - start, s.cfg.robot.program_start_s,
        settled - s.cfg.robot.settle_s - start - s.cfg.robot.program_start_s, s.cfg.robot.settle_s,
        deadline - start));
  }
}

void SimRobot::stop() noexcept {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  s.halt();
}

RobotState SimRobot::state() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  if (s.state != RobotState::Ready) return s.state;
  return s.segment ? RobotState::Moving : RobotState::Ready;
}

bool SimRobot::isMoving() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.segment.has_value();
}

bool SimRobot::isSettled() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return !s.segment && s.now >= s.settled_at;
}

std::optional<double> SimRobot::moveEndS() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  if (!s.segment) return std::nullopt;
  return s.segment->endS();
}

Eigen::Isometry3d SimRobot::truePose() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.truePose();
}

Eigen::Isometry3d SimRobot::commandedPose() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.commanded;
}

double SimRobot::linearSpeedMmPerS() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.segment ? s.segment->linearSpeedAt(s.now) : 0.0;
}

MoveLimits SimRobot::defaultLimits() const {
  const RobotConfig& r = world_.s_->cfg.robot;
  MoveLimits limits;
  limits.speed_mm_per_s = r.speed_mm_per_s;
  limits.accel_mm_per_s2 = r.accel_mm_per_s2;
  limits.angular_speed_rad_per_s = r.angular_speed_deg_per_s * kDegToRad;
  return limits;
}

void SimRobot::triggerProtectiveStop() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  s.apply({s.now, 0, RobotEvent::Kind::ProtectiveStop, 0.0});
}

void SimRobot::unlockProtectiveStop() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  if (s.state == RobotState::ProtectiveStop) s.setState(RobotState::Ready);
}

void SimRobot::disconnect() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  s.apply({s.now, 0, RobotEvent::Kind::ConnectionLoss, 0.0});
}

void SimRobot::reconnect() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  if (s.state == RobotState::Disconnected) s.setState(RobotState::Ready);
}

void SimRobot::setTruePose(const Eigen::Isometry3d& base_T_tool) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  s.segment.reset();
  s.pose_rest = base_T_tool;
  s.commanded = base_T_tool;
  s.settled_at = s.now;
}

std::uint64_t SimRobot::movesAccepted() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.moves;
}

// ------------------------------------------------------------------------------------------
// SimAeSensor

namespace {

/// Whether frame `index` finds the board unplugged (by hand or by a scripted fault).
bool aeUnpluggedAt(WorldState& s, std::uint64_t index) {
  return !s.plugged || s.aeFault(FaultKind::AeUnplugged, index);
}

IoError aeUnpluggedError(const WorldState& s) {
  return IoError(fmt::format(
      "sim AE: end of file on the AE line at t = {:.3f} s: the board is unplugged; plug it "
      "back in (SimAeSensor::replug) and reopen",
      s.now));
}

/// Frame `index`'s reading at the World's current time and pose (SimAeSensor::read and
/// readFrameEndingNow): the physics, the counting noise and the scripted reading faults.
AeReading frameReadingLocked(WorldState& s, std::uint64_t index) {
  ReadingTruth truth = s.truthAt(s.truePose());
  truth.jitter_samples = s.cfg.ae.trigger_jitter_samples * s.gauss();
  const double count_noise = s.gauss();
  AeReading r;
  r.ntotal = s.cfg.probe.element_count;
  r.es = truth.nearest_element;
  r.dly_samples = std::round(truth.tof_samples + truth.jitter_samples);
  // False counts of the board's noise add to the AE's (docs/simulator.md "AE sensitivity");
  // none at or below noise_onset_level, so the nominal setting reads as it always has.
  const double mean = truth.tc_expected + falseCountsPerFrame(s.cfg.ae, s.ae_level);
  if (mean > 0.0) {
    const double counts =
        std::min(std::round(mean + s.cfg.ae.tc_noise_scale * std::sqrt(mean) * count_noise),
                 s.cfg.ae.tc_saturation);
    r.tc = counts >= s.cfg.ae.tc_threshold ? static_cast<int>(counts) : 0;
  }
  if (s.aeFault(FaultKind::GarbageReading, index)) {
    const int n = r.ntotal;
    r.es = static_cast<int>(std::floor(s.uniform() * 3 * n)) - n;  // in [-n, 2n)
    r.dly_samples = std::round(-100.0 + 5100.0 * s.uniform());
    r.tc = static_cast<int>(std::floor(s.uniform() * 2.0 * s.cfg.ae.tc_max));
    truth.fault = "garbage";
  } else if (s.aeFault(FaultKind::StuckReading, index) && s.last_reading) {
    r = *s.last_reading;
    truth.fault = "stuck";
  }
  r.t_s = s.now;
  s.last_reading = r;
  s.last_truth = truth;
  return r;
}

}  // namespace

AeReading SimAeSensor::read(std::chrono::milliseconds timeout) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  const double timeout_s = static_cast<double>(timeout.count()) / 1000.0;
  const double deadline = s.now + timeout_s;
  for (;;) {
    if (aeUnpluggedAt(s, s.frames)) {
      ++s.frames;
      throw aeUnpluggedError(s);
    }
    const double t_next = s.now + s.cfg.ae.frame_period_s;
    if (t_next > deadline) {
      s.advanceTo(deadline, false);
      throw TimeoutError(fmt::format(
          "sim AE: no reading for {:.3f} s (until t = {:.3f} s): frames are being dropped; check "
          "the US machine's trigger out and the AE board's USB cable",
          timeout_s, s.now));
    }
    s.advanceTo(t_next, false);
    const std::uint64_t index = s.frames++;
    if (aeUnpluggedAt(s, index)) throw aeUnpluggedError(s);
    if (s.aeFault(FaultKind::DropReading, index)) continue;
    return frameReadingLocked(s, index);
  }
}

AeReading SimAeSensor::readFrameEndingNow() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  const std::uint64_t index = s.frames++;
  if (aeUnpluggedAt(s, index)) throw aeUnpluggedError(s);
  if (s.aeFault(FaultKind::DropReading, index))
    throw TimeoutError(fmt::format("sim AE: frame {} dropped at t = {:.3f} s", index, s.now));
  return frameReadingLocked(s, index);
}

AeSensor::SensitivityRange SimAeSensor::sensitivityRange() const {
  const AeConfig& ae = world_.s_->cfg.ae;
  return SensitivityRange{ae.sensitivity_min, ae.sensitivity_max, ae.sensitivity_step,
                          ae.sensitivity_nominal};
}

void SimAeSensor::setSensitivity(double level) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  const AeConfig& ae = s.cfg.ae;
  if (!(std::isfinite(level) && level >= ae.sensitivity_min && level <= ae.sensitivity_max)) {
    throw InvalidArgument(fmt::format(
        "sim AE: sensitivity {} is outside the board's range [{}, {}] (ae.sensitivity_min, "
        "ae.sensitivity_max)",
        level, ae.sensitivity_min, ae.sensitivity_max));
  }
  if (ae.sensitivity_step > 0.0) {
    const double k = (level - ae.sensitivity_min) / ae.sensitivity_step;
    if (std::abs(k - std::round(k)) > 1e-9 * std::max(1.0, std::abs(k))) {
      throw InvalidArgument(fmt::format(
          "sim AE: sensitivity {} is not a setting of the board: settings are {} + k x {}", level,
          ae.sensitivity_min, ae.sensitivity_step));
    }
  }
  if (!s.plugged) {
    throw IoError(fmt::format(
        "sim AE: cannot set the sensitivity at t = {:.3f} s: the board is unplugged; plug it "
        "back in (SimAeSensor::replug)",
        s.now));
  }
  // The board takes a command at the next frame boundary: readings from then on use it.
  s.advanceTo(s.now + ae.frame_period_s, false);
  s.ae_level = level;
}

std::optional<double> SimAeSensor::sensitivity() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.ae_level;
}

void SimAeSensor::unplug() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  s.plugged = false;
}

void SimAeSensor::replug() {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  s.plugged = true;
}

bool SimAeSensor::plugged() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.plugged;
}

std::uint64_t SimAeSensor::framesSeen() const {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  return s.frames;
}

}  // namespace aecal::sim
