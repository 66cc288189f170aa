#include "aecal/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include <fmt/format.h>

#include "aecal/core/error.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/sim/physics.hpp"

namespace aecal::sim {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Matrix3d rotationFromVector(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

std::string mm3(const Eigen::Vector3d& v) {
  return fmt::format("({:.1f}, {:.1f}, {:.1f}) mm", v.x(), v.y(), v.z());
}

/// One linear move in progress: translation and rotation follow `profile` (the slower of the
/// two components) normalised to [0, 1], stretched in time by `time_scale`.
struct Segment {
  Eigen::Isometry3d from = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d to = Eigen::Isometry3d::Identity();
  double t0 = 0.0;
  double time_scale = 1.0;
  TrapezoidProfile profile;

  double endS() const { return t0 + time_scale * profile.durationS(); }

  Eigen::Isometry3d poseAt(double t) const {
    const double tau = (t - t0) / time_scale;
    const double u = profile.distance > 0.0 ? profile.positionAt(tau) / profile.distance : 1.0;
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = from.translation() + u * (to.translation() - from.translation());
    const Eigen::AngleAxisd rel(from.linear().transpose() * to.linear());
    p.linear() = from.linear() * Eigen::AngleAxisd(u * rel.angle(), rel.axis()).toRotationMatrix();
    return p;
  }

  /// Speed of the normalised profile times the translation length [mm/s].
  double linearSpeedAt(double t) const {
    const double tau = (t - t0) / time_scale;
    if (profile.distance <= 0.0) return 0.0;
    const double h = 1e-4;
    const double du =
        (profile.positionAt(tau + h) - profile.positionAt(tau - h)) / (2.0 * h) / profile.distance;
    return du / time_scale * (to.translation() - from.translation()).norm();
  }
};

struct RobotEvent {
  double t = 0.0;
  std::uint64_t seq = 0;
  enum class Kind { ProtectiveStop, ConnectionLoss, Reconnect } kind = Kind::ProtectiveStop;
  double duration_s = 0.0;  ///< ConnectionLoss: how long (0 = until reconnect())
};

bool activeByCount(const Fault& f, std::uint64_t index) {
  return f.trigger == FaultTrigger::Count && index >= f.first &&
         (f.count == 0 || index - f.first < f.count);
}

bool activeByTime(const Fault& f, double t) {
  return f.trigger == FaultTrigger::Time && t >= f.start_s &&
         (f.duration_s == 0.0 || t < f.start_s + f.duration_s);
}

}  // namespace

struct WorldState {
  explicit WorldState(SimConfig c) : cfg(std::move(c)), rng(cfg.seed) {}

  SimConfig cfg;
  std::mt19937_64 rng;
  std::normal_distribution<double> n01{0.0, 1.0};
  std::uniform_real_distribution<double> u01{0.0, 1.0};
  mutable std::recursive_mutex mu;
  double now = 0.0;

  // Ground truth.
  Eigen::Isometry3d X_true = Eigen::Isometry3d::Identity();
  Eigen::Vector3d P = Eigen::Vector3d::Zero();
  Eigen::Vector3d ae_axis = Eigen::Vector3d::UnitZ();
  double sos_true = 0.0;
  TaughtPoses taught;

  // Robot.
  Eigen::Isometry3d pose_rest = Eigen::Isometry3d::Identity();  ///< executed pose when still
  Eigen::Isometry3d commanded = Eigen::Isometry3d::Identity();
  std::optional<Segment> segment;
  double settled_at = 0.0;
  RobotState state = RobotState::Ready;  ///< Ready, ProtectiveStop or Disconnected (Moving derived)
  double state_since = 0.0;
  std::uint64_t moves = 0;
  std::vector<RobotEvent> events;
  std::uint64_t event_seq = 0;
  bool interrupted = false;  ///< a stop or a connection loss struck since moveTo began

  // AE.
  bool plugged = true;
  std::uint64_t frames = 0;
  std::optional<AeReading> last_reading;
  std::optional<ReadingTruth> last_truth;

  std::vector<Fault> faults;

  double gauss() { return n01(rng); }
  double uniform() { return u01(rng); }
  Eigen::Vector3d gauss3() {
    const double a = gauss();
    const double b = gauss();
    const double c = gauss();
    return {a, b, c};
  }
  Eigen::Vector3d unitVector() {
    Eigen::Vector3d v = gauss3();
    while (v.norm() < 1e-12) v = gauss3();
    return v.normalized();
  }

  Eigen::Isometry3d truePose() const { return segment ? segment->poseAt(now) : pose_rest; }

  /// Stop the arm where it is at `now`.
  void halt() {
    if (segment) {
      pose_rest = segment->poseAt(now);
      segment.reset();
      settled_at = now + cfg.robot.settle_s;
    }
  }

  void setState(RobotState s) {
    state = s;
    state_since = now;
  }

  /// Move time to `t` (>= now) without processing events; completes a move that ends by then.
  void setTime(double t) {
    now = std::max(now, t);
    if (segment && now >= segment->endS()) {
      pose_rest = segment->to;
      settled_at = segment->endS() + cfg.robot.settle_s;
      segment.reset();
    }
  }

  void schedule(double t, RobotEvent::Kind kind, double duration_s = 0.0) {
    events.push_back({t, event_seq++, kind, duration_s});
  }

  void apply(const RobotEvent& e) {
    switch (e.kind) {
      case RobotEvent::Kind::ProtectiveStop:
        halt();
        if (state != RobotState::Disconnected) setState(RobotState::ProtectiveStop);
        interrupted = true;
        break;
      case RobotEvent::Kind::ConnectionLoss:
        halt();
        setState(RobotState::Disconnected);
        interrupted = true;
        if (e.duration_s > 0.0) schedule(now + e.duration_s, RobotEvent::Kind::Reconnect);
        break;
      case RobotEvent::Kind::Reconnect:
        if (state == RobotState::Disconnected) setState(RobotState::Ready);
        break;
    }
  }

  /// Advance to `t_end`, striking scheduled events in time order. With `stop_on_interrupt`,
  /// returns right after an event that interrupts motion.
  void advanceTo(double t_end, bool stop_on_interrupt) {
    for (;;) {
      auto next = events.end();
      for (auto it = events.begin(); it != events.end(); ++it) {
        if (it->t <= t_end && (next == events.end() || it->t < next->t ||
                               (it->t == next->t && it->seq < next->seq))) {
          next = it;
        }
      }
      if (next == events.end()) break;
      const RobotEvent e = *next;
      events.erase(next);
      setTime(e.t);
      apply(e);
      if (stop_on_interrupt && interrupted) return;
    }
    setTime(t_end);
  }

  bool aeFault(FaultKind kind, std::uint64_t index) const {
    for (const Fault& f : faults) {
      if (f.kind == kind && (activeByCount(f, index) || activeByTime(f, now))) return true;
    }
    return false;
  }

  /// Motion-time factor of SlowController faults for the move with `index`, now.
  double slowFactor(std::uint64_t index) const {
    double factor = 1.0;
    for (const Fault& f : faults) {
      if (f.kind == FaultKind::SlowController &&
          (activeByCount(f, index) || activeByTime(f, now))) {
        factor *= f.slow_factor;
      }
    }
    return factor;
  }

  void addFault(const Fault& f) {
    faults.push_back(f);
    if (f.trigger != FaultTrigger::Time) return;
    if (f.kind == FaultKind::ProtectiveStop) {
      schedule(f.start_s, RobotEvent::Kind::ProtectiveStop);
    } else if (f.kind == FaultKind::ConnectionLoss) {
      schedule(f.start_s, RobotEvent::Kind::ConnectionLoss, f.duration_s);
    }
  }

  ReadingTruth truthAt(const Eigen::Isometry3d& base_T_tool) const {
    const ProbeGeometry& probe = cfg.probe;
    ReadingTruth truth;
    truth.t_s = now;
    truth.base_T_tool_true = base_T_tool;
    truth.tool_T_image_true = X_true;
    truth.P_base = P;
    truth.sos_true_m_per_s = sos_true;
    truth.sos_assumed_m_per_s = cfg.probe.sos_m_per_s;
    const Eigen::Isometry3d base_T_image = base_T_tool * X_true;
    truth.p_image_true = base_T_image.inverse() * P;
    truth.nearest_element = nearestElement(probe, truth.p_image_true);
    truth.tof_samples =
        timeOfFlightSamples(probe, sos_true, truth.p_image_true, truth.nearest_element);
    const Eigen::Vector3d element_base =
        base_T_image * Eigen::Vector3d(elementXMm(probe, truth.nearest_element), 0.0, 0.0);
    const Eigen::Vector3d beam = element_base - P;
    truth.beam_angle_rad =
        beam.norm() > 0.0 ? std::acos(std::clamp(beam.normalized().dot(ae_axis), -1.0, 1.0)) : 0.0;
    truth.elevational_sigma_mm = elevationalSigmaMm(cfg.beam, truth.p_image_true.z());
    truth.tc_expected = expectedTc(cfg, truth.p_image_true, truth.beam_angle_rad);
    return truth;
  }

  std::string robotWhere() const { return fmt::format("at t = {:.3f} s", now); }
};

// ------------------------------------------------------------------------------------------
// SimClock

double SimClock::nowS() const { return world_.nowS(); }

void SimClock::sleepForS(double duration_s) { world_.advanceS(duration_s); }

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

void SimRobot::moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
                      std::chrono::milliseconds timeout) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  beginMove(base_T_tool, limits);
  s.interrupted = false;
  const double start = s.now;
  const double deadline = start + static_cast<double>(timeout.count()) / 1000.0;
  const double motion_end = s.segment ? s.segment->endS() : start;
  const double settled = motion_end + s.cfg.robot.settle_s;
  s.advanceTo(std::min(settled, deadline), /*stop_on_interrupt=*/true);
  if (s.interrupted) {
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
  if (s.now < settled) {
    s.halt();
    throw TimeoutError(fmt::format(
        "sim UR5: the move to {} needs {:.2f} s (motion {:.2f} s + settle {:.2f} s) but the "
        "timeout is {:.2f} s; the arm was stopped. Raise the timeout or the speed, or check for a "
        "slow controller",
        mm3(base_T_tool.translation()), settled - start, motion_end - start, s.cfg.robot.settle_s,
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

AeReading SimAeSensor::read(std::chrono::milliseconds timeout) {
  WorldState& s = *world_.s_;
  std::lock_guard lock(s.mu);
  const double timeout_s = static_cast<double>(timeout.count()) / 1000.0;
  const double deadline = s.now + timeout_s;
  auto unplugged = [&s](std::uint64_t index) {
    if (s.plugged && !s.aeFault(FaultKind::AeUnplugged, index)) return false;
    return true;
  };
  auto unpluggedError = [&s]() {
    return IoError(fmt::format(
        "sim AE: end of file on the AE line at t = {:.3f} s: the board is unplugged; plug it "
        "back in (SimAeSensor::replug) and reopen",
        s.now));
  };
  for (;;) {
    if (unplugged(s.frames)) {
      ++s.frames;
      throw unpluggedError();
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
    if (unplugged(index)) throw unpluggedError();
    if (s.aeFault(FaultKind::DropReading, index)) continue;

    ReadingTruth truth = s.truthAt(s.truePose());
    truth.jitter_samples = s.cfg.ae.trigger_jitter_samples * s.gauss();
    const double count_noise = s.gauss();
    AeReading r;
    r.ntotal = s.cfg.probe.element_count;
    r.es = truth.nearest_element;
    r.dly_samples = std::round(truth.tof_samples + truth.jitter_samples);
    if (truth.tc_expected > 0.0) {
      const double counts = std::round(
          truth.tc_expected + s.cfg.ae.tc_noise_scale * std::sqrt(truth.tc_expected) * count_noise);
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

// ------------------------------------------------------------------------------------------
// World

World::World(SimConfig config)
    : s_(std::make_unique<WorldState>((config.validate(), std::move(config)))),
      clock_(*this),
      robot_(*this),
      ae_(*this) {
  WorldState& s = *s_;
  s.X_true = holderTransform(s.cfg.holder);
  s.P = s.cfg.ae.P_base;
  s.ae_axis = s.cfg.ae.axis_base.normalized();
  s.sos_true = trueSpeedOfSoundMPerS(s.cfg.water);

  // The user's teach-in, drawn in a fixed order.
  const TeachConfig& t = s.cfg.teach;
  const double yaw = t.image_yaw_deg * kDegToRad;
  Eigen::Matrix3d R_nominal;
  const Eigen::Vector3d x_axis(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d z_axis(0.0, 0.0, -1.0);  // looking down into the tank
  R_nominal.col(0) = x_axis;
  R_nominal.col(1) = z_axis.cross(x_axis);
  R_nominal.col(2) = z_axis;
  const Eigen::Matrix3d base_R_image =
      R_nominal * rotationFromVector(t.rotation_error_deg * kDegToRad * s.gauss3());
  const Eigen::Vector3d p_O =
      Eigen::Vector3d(0.0, t.elevation_offset_mm, t.ae_depth_mm) + t.position_error_mm * s.gauss3();
  TaughtPoses& taught = s.taught;
  taught.base_T_tool_O = toolPoseSeeing(p_O, base_R_image);
  for (int axis = 0; axis < 2; ++axis) {
    const Eigen::Vector3d dir =
        rotationFromVector(t.direction_error_deg * kDegToRad * s.gauss3()) * base_R_image.col(axis);
    Eigen::Isometry3d pose = taught.base_T_tool_O;
    pose.translation() += t.axis_length_mm * dir;
    (axis == 0 ? taught.base_T_tool_Px : taught.base_T_tool_Py) = pose;
  }
  taught.tool_t_image_offset =
      s.X_true.translation() + t.offset_error_mm * (0.5 + 0.5 * s.uniform()) * s.unitVector();

  s.pose_rest = taught.base_T_tool_O;
  s.commanded = taught.base_T_tool_O;
  for (const Fault& f : s.cfg.faults) s.addFault(f);
}

World::~World() = default;

const SimConfig& World::config() const { return s_->cfg; }

double World::nowS() const {
  std::lock_guard lock(s_->mu);
  return s_->now;
}

void World::advanceS(double dt_s) {
  std::lock_guard lock(s_->mu);
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s)) {
    throw InvalidArgument(
        fmt::format("sim clock: cannot advance by {} s; need a finite dt >= 0", dt_s));
  }
  s_->advanceTo(s_->now + dt_s, false);
}

Eigen::Isometry3d World::trueToolTImage() const {
  std::lock_guard lock(s_->mu);
  return s_->X_true;
}

Eigen::Vector3d World::trueAeBase() const {
  std::lock_guard lock(s_->mu);
  return s_->P;
}

double World::sosTrueMPerS() const {
  std::lock_guard lock(s_->mu);
  return s_->sos_true;
}

double World::sosAssumedMPerS() const {
  std::lock_guard lock(s_->mu);
  return s_->cfg.probe.sos_m_per_s;
}

GroundTruth World::groundTruth() const {
  std::lock_guard lock(s_->mu);
  return GroundTruth{s_->X_true, s_->P, s_->sos_true};
}

Eigen::Vector3d World::aeInImageTrue() const {
  std::lock_guard lock(s_->mu);
  return (s_->truePose() * s_->X_true).inverse() * s_->P;
}

std::optional<ReadingTruth> World::lastReadingTruth() const {
  std::lock_guard lock(s_->mu);
  return s_->last_truth;
}

ReadingTruth World::truthAt(const Eigen::Isometry3d& base_T_tool_true) const {
  std::lock_guard lock(s_->mu);
  return s_->truthAt(base_T_tool_true);
}

Eigen::Isometry3d World::toolPoseSeeing(const Eigen::Vector3d& p_image,
                                        const Eigen::Matrix3d& base_R_image) const {
  std::lock_guard lock(s_->mu);
  Eigen::Isometry3d base_T_image = Eigen::Isometry3d::Identity();
  base_T_image.linear() = base_R_image;
  base_T_image.translation() = s_->P - base_R_image * p_image;
  return base_T_image * s_->X_true.inverse();
}

const TaughtPoses& World::taught() const { return s_->taught; }

Teach World::teach() const {
  const TaughtPoses& taught = s_->taught;
  Teach t;
  t.base_T_tool_O = taught.base_T_tool_O;
  t.base_t_Px = taught.base_T_tool_Px.translation();
  t.base_t_Py = taught.base_T_tool_Py.translation();
  t.tool_t_image_offset = taught.tool_t_image_offset;
  t.base_up = Eigen::Vector3d::UnitZ();  // the taught image z is about -z (TeachConfig)
  return t;
}

ProbeGeometry World::localisingProbe() const {
  ProbeGeometry probe = s_->cfg.probe;
  probe.sos_m_per_s = waterSpeedOfSoundMPerS(s_->cfg.water.temperature_c);
  return probe;
}

Eigen::Isometry3d World::remount() {
  WorldState& s = *s_;
  std::lock_guard lock(s.mu);
  const HolderConfig& h = s.cfg.holder;
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  const double magnitude = h.remount_min_mm + (h.remount_max_mm - h.remount_min_mm) * s.uniform();
  delta.translation() = magnitude * s.unitVector();
  delta.linear() = rotationFromVector(h.remount_deg * kDegToRad * s.unitVector());
  s.X_true = s.X_true * delta;
  return s.X_true;
}

void World::addFault(const Fault& fault) {
  std::lock_guard lock(s_->mu);
  SimConfig probe_config;
  probe_config.faults = {fault};
  probe_config.validate();
  s_->addFault(fault);
}

void World::clearFaults() {
  std::lock_guard lock(s_->mu);
  s_->faults.clear();
  s_->events.erase(
      std::remove_if(s_->events.begin(), s_->events.end(),
                     [](const RobotEvent& e) { return e.kind != RobotEvent::Kind::Reconnect; }),
      s_->events.end());
}

std::mt19937_64& World::rng() { return s_->rng; }

}  // namespace aecal::sim
