#include "aecal/ur/ur_robot.hpp"

#include <atomic>
#include <cmath>
#include <iomanip>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include "aecal/core/error.hpp"
#include "aecal/core/ur_pose.hpp"
#include "aecal/ur/errors.hpp"

namespace aecal::ur {
namespace {

using SteadyClock = std::chrono::steady_clock;

constexpr std::uint32_t kStopBits =
    rtde::safety_bit::kProtectiveStopped | rtde::safety_bit::kSafeguardStopped |
    rtde::safety_bit::kSystemEmergencyStopped | rtde::safety_bit::kRobotEmergencyStopped |
    rtde::safety_bit::kEmergencyStopped | rtde::safety_bit::kViolation | rtde::safety_bit::kFault;
constexpr std::uint32_t kEStopBits = rtde::safety_bit::kSystemEmergencyStopped |
                                     rtde::safety_bit::kRobotEmergencyStopped |
                                     rtde::safety_bit::kEmergencyStopped;

std::string fixed(double x, int decimals) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << x;
  return s.str();
}

std::string point(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << "(" << p.x() << ", " << p.y() << ", " << p.z()
    << ") mm";
  return s.str();
}

Eigen::Matrix<double, 6, 1> toVector(const std::array<double, 6>& a) {
  Eigen::Matrix<double, 6, 1> v;
  for (int i = 0; i < 6; ++i) v[i] = a[static_cast<std::size_t>(i)];
  return v;
}

double rotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

/// The safety_status_bits bit of each safety_mode that is a stop.
constexpr std::pair<std::int32_t, std::uint32_t> kStopBitOfMode[] = {
    {rtde::safety_mode::kProtectiveStop, rtde::safety_bit::kProtectiveStopped},
    {rtde::safety_mode::kSafeguardStop, rtde::safety_bit::kSafeguardStopped},
    {rtde::safety_mode::kSystemEmergencyStop, rtde::safety_bit::kSystemEmergencyStopped},
    {rtde::safety_mode::kRobotEmergencyStop, rtde::safety_bit::kRobotEmergencyStopped},
    {rtde::safety_mode::kViolation, rtde::safety_bit::kViolation},
    {rtde::safety_mode::kFault, rtde::safety_bit::kFault},
};

/// Safety stop bits of a sample, from safety_status_bits or, without it, from safety_mode.
std::uint32_t stopBits(const RtdeSample& s) {
  if (s.safety_status_bits) return *s.safety_status_bits & kStopBits;
  if (!s.safety_mode) return 0;
  for (const auto& [mode, bit] : kStopBitOfMode)
    if (*s.safety_mode == mode) return bit;
  return 0;
}

std::string describeStop(std::uint32_t bits) {
  if (bits & kEStopBits) {
    return "emergency stop (safety_status_bits 0x" + [&] {
      std::ostringstream s;
      s << std::hex << bits;
      return s.str();
    }() + "); release the e-stop button, then reset the robot on the pendant";
  }
  if (bits & rtde::safety_bit::kProtectiveStopped) {
    return "protective stop; inspect its cause (collision, limit), then unlock it on the pendant "
           "or with the dashboard command 'unlock protective stop'";
  }
  if (bits & rtde::safety_bit::kSafeguardStopped) {
    return "safeguard stop (a safety input is open); close the safeguard, then resume";
  }
  return "safety violation or fault; see the pendant's log and restart the safety system";
}

/// The error of a move program the controller did not start within program_start_timeout_s.
IoError programNotStarted(const std::string& robot, const UrRobotOptions& o) {
  return IoError(robot + ": the controller did not run the move program within " +
                 fixed(o.program_start_timeout_s, 1) +
                 " s; check that the robot is in remote control mode (e-Series), that the "
                 "secondary interface (port " +
                 std::to_string(o.secondary_port) + ") is enabled, and the pendant's log");
}

}  // namespace

struct UrRobot::StopState {
  std::atomic<std::uint64_t> stops{0};
  mutable std::mutex m;
  std::optional<std::string> last_error;
};

struct UrRobot::History {
  explicit History(double span_s) : poses(span_s) {}
  mutable std::mutex m;
  PoseHistory poses;  // guarded by m
};

struct UrRobot::MovePlan {
  Eigen::Isometry3d target;
  std::string program;
  double motion_s = 0;   ///< trapezoidal motion time [s]
  double timeout_s = 0;  ///< 1.5 x motion_s + 2 s [s]
  std::uint64_t stops_at_start = 0;
  RtdeSample s0;  ///< the sample the plan started from
};

struct UrRobot::ActiveMove {
  MovePlan plan;
  SteadyClock::time_point t_send;
};

namespace {

/// Where a sample puts the arm against a move's target.
struct MoveCheck {
  bool playing = false, at_rest = false, on_target = false;
  double err_mm = 0, err_rad = 0;
};

MoveCheck checkMove(const RtdeSample& s, const Eigen::Isometry3d& target, const UrRobotOptions& o) {
  MoveCheck c;
  const Eigen::Isometry3d now = fromUrPose(toVector(*s.actual_tcp_pose));
  c.err_mm = (now.translation() - target.translation()).norm();
  c.err_rad = rotationAngle(now.linear(), target.linear());
  double speed_mm = 0, speed_rad = 0;
  if (s.actual_tcp_speed) {
    const auto sp = toVector(*s.actual_tcp_speed);
    speed_mm = sp.head<3>().norm() * 1000.0;
    speed_rad = sp.tail<3>().norm();
  }
  c.playing = s.runtime_state && *s.runtime_state == rtde::runtime_state::kPlaying;
  c.at_rest = speed_mm < o.settled_speed_mm_per_s && speed_rad < o.settled_angular_speed_rad_per_s;
  c.on_target = c.err_mm <= o.position_tolerance_mm && c.err_rad <= o.rotation_tolerance_rad;
  return c;
}

std::chrono::milliseconds ceilMs(double s) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::ceil(std::max(0.0, s) * 1000.0)));
}

/// RobotStopError for the move of `who` to `target` when sample `s` shows a safety stop, or when
/// stop() was called since the move began (the stop count moved from `stops_at_start`).
void throwIfStopped(const std::string& who, const Eigen::Isometry3d& target, const RtdeSample& s,
                    std::uint64_t stops_now, std::uint64_t stops_at_start) {
  if (const auto bits = stopBits(s))
    throw RobotStopError(who + ": move to " + point(target.translation()) + " aborted by " +
                         describeStop(bits));
  if (stops_now != stops_at_start)
    throw RobotStopError(who + ": move to " + point(target.translation()) +
                         " interrupted by stop()");
}

}  // namespace

UrRobot::UrRobot(UrRobotOptions options)
    : options_(std::move(options)),
      history_(std::make_unique<History>(std::isfinite(options_.pose_history_s) &&
                                                 options_.pose_history_s > 0
                                             ? options_.pose_history_s
                                             : 2.0)),
      rtde_([&] {
        RtdeClientOptions o;
        o.host = options_.host;
        o.port = options_.rtde_port;
        o.frequency_hz = options_.rtde_frequency_hz;
        o.request_timeout = options_.io_timeout;
        // Every sample into the pose history, stamped on receipt (poseAt).
        o.on_sample = [h = history_.get(), stamp_clock = options_.clock](const RtdeSample& s) {
          if (!s.actual_tcp_pose) return;
          const double receipt =
              stamp_clock ? stamp_clock->nowS()
                          : std::chrono::duration<double>(s.received_at.time_since_epoch()).count();
          const Eigen::Isometry3d pose = fromUrPose(toVector(*s.actual_tcp_pose));
          std::lock_guard lk(h->m);
          h->poses.add(receipt, s.timestamp_s.value_or(receipt), pose);
        };
        return o;
      }()),
      dashboard_(DashboardOptions{options_.host, options_.dashboard_port, options_.io_timeout}),
      script_(options_.host, options_.secondary_port, options_.io_timeout),
      stop_(std::make_unique<StopState>()) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  if (!positive(options_.position_tolerance_mm) || !positive(options_.rotation_tolerance_rad) ||
      !positive(options_.settled_speed_mm_per_s) ||
      !positive(options_.settled_angular_speed_rad_per_s) ||
      !positive(options_.stop_accel_m_per_s2) || !positive(options_.program_start_timeout_s) ||
      !positive(options_.pose_history_s)) {
    throw InvalidArgument(
        "UrRobotOptions: tolerances, settled speeds, stop_accel_m_per_s2, "
        "program_start_timeout_s and pose_history_s must be finite and > 0");
  }
  rtde_.connect();
  // The stream is only useful once data flows: wait for the first sample.
  rtde_.waitForNext(0, options_.io_timeout);
}

UrRobot::~UrRobot() = default;

std::string UrRobot::name() const { return "UR at " + options_.host; }

RtdeSample UrRobot::sampleOrThrow() {
  if (!rtde_.connected()) {
    throw ConnectionError(name() + ": " + rtde_.lastError().value_or("RTDE stream not connected") +
                          "");
  }
  if (auto s = rtde_.latest()) return *s;
  return rtde_.waitForNext(0, options_.io_timeout);
}

Eigen::Isometry3d UrRobot::pose() {
  const RtdeSample s = sampleOrThrow();
  if (!s.actual_tcp_pose) {
    throw InvalidArgument(name() + ": the RTDE recipe has no actual_TCP_pose");
  }
  return fromUrPose(toVector(*s.actual_tcp_pose));
}

RobotState UrRobot::state() {
  if (!rtde_.connected()) return RobotState::Disconnected;
  const auto s = rtde_.latest();
  if (!s) return RobotState::Disconnected;
  const std::uint32_t bits = stopBits(*s);
  if (bits & kEStopBits) return RobotState::EmergencyStop;
  if (bits) return RobotState::ProtectiveStop;
  const bool playing = s->runtime_state && *s->runtime_state == rtde::runtime_state::kPlaying;
  const bool moving =
      s->actual_tcp_speed &&
      toVector(*s->actual_tcp_speed).head<3>().norm() * 1000.0 > options_.settled_speed_mm_per_s;
  return playing || moving ? RobotState::Moving : RobotState::Ready;
}

UrRobot::MovePlan UrRobot::planMove(const Eigen::Isometry3d& base_T_tool,
                                    const MoveLimits& limits) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  if (!positive(limits.speed_mm_per_s) || !positive(limits.accel_mm_per_s2) ||
      !positive(limits.angular_speed_rad_per_s)) {
    throw InvalidArgument(name() + ": move limits must be finite and > 0 (speed " +
                          std::to_string(limits.speed_mm_per_s) + " mm/s, accel " +
                          std::to_string(limits.accel_mm_per_s2) + " mm/s^2, angular speed " +
                          std::to_string(limits.angular_speed_rad_per_s) + " rad/s)");
  }
  if (!base_T_tool.matrix().allFinite()) {
    throw InvalidArgument(name() + ": move target has non-finite entries");
  }
  MovePlan plan;
  plan.target = base_T_tool;
  plan.stops_at_start = stop_->stops.load();
  plan.s0 = sampleOrThrow();
  const RtdeSample& s0 = plan.s0;
  if (const auto bits = stopBits(s0)) {
    throw RobotStopError(name() + " cannot move: " + describeStop(bits));
  }
  if (s0.robot_mode && *s0.robot_mode != rtde::robot_mode::kRunning) {
    throw RobotStopError(name() + " cannot move: robot mode is " +
                         dashboard::robotModeName(*s0.robot_mode) +
                         "; power on and release the brakes on the pendant");
  }
  if (!s0.actual_tcp_pose)
    throw InvalidArgument(name() + ": the RTDE recipe has no actual_TCP_pose");
  const Eigen::Isometry3d start = fromUrPose(toVector(*s0.actual_tcp_pose));

  // Plan a and v in UR units. movel takes one speed: for a pure rotation UR reads it as
  // rad/s; otherwise the linear cruise speed is lowered so the rotation's cruise rate stays
  // within limits.angular_speed_rad_per_s (both parts share one profile).
  const double d_mm = (base_T_tool.translation() - start.translation()).norm();
  const double angle = rotationAngle(start.linear(), base_T_tool.linear());
  const double omega = limits.angular_speed_rad_per_s;
  const double angular_accel = omega * limits.accel_mm_per_s2 / limits.speed_mm_per_s;
  double v, a;
  if (d_mm < 1e-3 && angle > 1e-9) {
    v = omega;
    a = angular_accel;
    plan.motion_s = trapezoidDurationS(angle, omega, angular_accel);
  } else {
    double v_mm = limits.speed_mm_per_s;
    if (angle > 1e-9) v_mm = std::min(v_mm, d_mm * omega / angle);
    v = v_mm / 1000.0;
    a = limits.accel_mm_per_s2 / 1000.0;
    plan.motion_s = std::max(trapezoidDurationS(d_mm, v_mm, limits.accel_mm_per_s2),
                             trapezoidDurationS(angle, omega, angular_accel));
  }
  // Clamp to what the script formatter accepts (and a UR can do).
  v = std::min(v, 3.0);
  a = std::min(a, 20.0);
  plan.timeout_s = 1.5 * plan.motion_s + 2.0;
  plan.program = urscript::movelProgram(toUrPose(base_T_tool), a, v);
  return plan;
}

void UrRobot::moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
                     std::chrono::milliseconds timeout) {
  const MovePlan plan = planMove(base_T_tool, limits);
  const double motion_s = plan.motion_s;
  const double timeout_s = std::min(static_cast<double>(timeout.count()) / 1000.0, plan.timeout_s);

  const auto t_send = SteadyClock::now();
  script_.send(plan.program);

  bool seen_running = false;
  std::uint64_t seq = plan.s0.sequence;
  while (true) {
    const double elapsed_s = std::chrono::duration<double>(SteadyClock::now() - t_send).count();
    const double left_s = timeout_s - elapsed_s;
    if (left_s <= 0) {
      stop();
      throw TimeoutError(name() + ": move to " + point(base_T_tool.translation()) +
                         " not complete after " + fixed(timeout_s, 1) + " s (motion time " +
                         fixed(motion_s, 1) + " s); the arm was stopped");
    }
    const RtdeSample s = rtde_.waitForNext(seq, ceilMs(left_s));
    seq = s.sequence;
    throwIfStopped(name(), base_T_tool, s, stop_->stops.load(), plan.stops_at_start);
    if (!s.actual_tcp_pose) continue;
    const MoveCheck c = checkMove(s, base_T_tool, options_);
    if (c.playing || !c.at_rest) seen_running = true;
    if (!c.playing && c.at_rest && c.on_target) return;
    if (seen_running && !c.playing && c.at_rest && !c.on_target) {
      throw RobotStopError(name() + ": move to " + point(base_T_tool.translation()) + " ended " +
                           fixed(c.err_mm, 2) + " mm / " +
                           fixed(c.err_rad * 180.0 / 3.141592653589793, 2) +
                           " deg from the target without a safety stop; the program was stopped "
                           "or replaced (another program sent? stop()?)");
    }
    if (!seen_running && elapsed_s > options_.program_start_timeout_s) {
      throw programNotStarted(name(), options_);
    }
  }
}

bool UrRobot::startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) {
  active_.reset();
  // A program still running (a previous move's, or the stopl of stop()): let it end first, so
  // that what the stream shows after the send is this program's.
  {
    const auto t0 = SteadyClock::now();
    RtdeSample s = sampleOrThrow();
    while (s.actual_tcp_pose && !stopBits(s)) {
      const MoveCheck c = checkMove(s, base_T_tool, options_);
      if (!c.playing && c.at_rest) break;
      const double left_s = options_.program_start_timeout_s -
                            std::chrono::duration<double>(SteadyClock::now() - t0).count();
      if (left_s <= 0) break;  // send anyway: the new program replaces it
      try {
        s = rtde_.waitForNext(s.sequence, ceilMs(left_s));
      } catch (const TimeoutError&) {
        break;
      }
    }
  }
  MovePlan plan = planMove(base_T_tool, limits);
  const auto t_send = SteadyClock::now();
  script_.send(plan.program);
  std::uint64_t seq = plan.s0.sequence;
  const Eigen::Isometry3d start = fromUrPose(toVector(*plan.s0.actual_tcp_pose));
  const bool trivial =
      (start.translation() - base_T_tool.translation()).norm() <= options_.position_tolerance_mm &&
      rotationAngle(start.linear(), base_T_tool.linear()) <= options_.rotation_tolerance_rad;
  while (true) {
    const double elapsed_s = std::chrono::duration<double>(SteadyClock::now() - t_send).count();
    const double left_s = options_.program_start_timeout_s - elapsed_s;
    if (left_s <= 0) {
      throw programNotStarted(name(), options_);
    }
    RtdeSample s;
    try {
      s = rtde_.waitForNext(seq, ceilMs(left_s));
    } catch (const TimeoutError&) {
      continue;  // the program-start deadline above says what is wrong
    }
    seq = s.sequence;
    throwIfStopped(name(), base_T_tool, s, stop_->stops.load(), plan.stops_at_start);
    if (!s.actual_tcp_pose) continue;
    const MoveCheck c = checkMove(s, base_T_tool, options_);
    if (c.playing || !c.at_rest) break;
    // A move to where the arm already is may run between two samples: done.
    if (trivial && c.on_target) return true;
  }
  active_ = std::make_unique<ActiveMove>(ActiveMove{std::move(plan), t_send});
  return true;
}

bool UrRobot::moveInProgress() {
  if (!active_) return false;
  const RtdeSample s = sampleOrThrow();
  const MovePlan& plan = active_->plan;
  if (stopBits(s) || stop_->stops.load() != plan.stops_at_start) {
    active_.reset();  // state() says which stop
    return false;
  }
  if (!s.actual_tcp_pose) return true;
  const MoveCheck c = checkMove(s, plan.target, options_);
  if (!c.playing && c.at_rest) {
    const Eigen::Vector3d target = plan.target.translation();
    active_.reset();
    if (c.on_target) return false;
    throw RobotStopError(name() + ": move to " + point(target) + " ended " + fixed(c.err_mm, 2) +
                         " mm / " + fixed(c.err_rad * 180.0 / 3.141592653589793, 2) +
                         " deg from the target without a safety stop; the program was stopped "
                         "or replaced (another program sent?)");
  }
  const double elapsed_s =
      std::chrono::duration<double>(SteadyClock::now() - active_->t_send).count();
  if (elapsed_s > plan.timeout_s) {
    const Eigen::Vector3d target = plan.target.translation();
    const double timeout_s = plan.timeout_s, motion_s = plan.motion_s;
    active_.reset();
    stop();
    throw TimeoutError(name() + ": move to " + point(target) + " not complete after " +
                       fixed(timeout_s, 1) + " s (motion time " + fixed(motion_s, 1) +
                       " s); the arm was stopped");
  }
  return true;
}

std::optional<Eigen::Isometry3d> UrRobot::poseAt(double t_s) {
  if (!std::isfinite(t_s)) return std::nullopt;
  const auto deadline = SteadyClock::now() + std::chrono::milliseconds(50);
  std::uint64_t seq = 0;
  if (const auto l = rtde_.latest()) seq = l->sequence;
  for (;;) {
    std::optional<double> newest;
    {
      std::lock_guard lk(history_->m);
      if (auto p = history_->poses.at(t_s)) return p;
      newest = history_->poses.newestStampS();
    }
    // Before the history: nothing to wait for. Past it: the stream has not passed t_s yet.
    if (!newest || t_s < *newest || !rtde_.connected()) return std::nullopt;
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - SteadyClock::now());
    if (left.count() <= 0) return std::nullopt;
    try {
      seq = rtde_.waitForNext(seq, left).sequence;
    } catch (const Error&) {
      return std::nullopt;
    }
  }
}

void UrRobot::stop() noexcept {
  stop_->stops.fetch_add(1);
  try {
    script_.send(urscript::stoplProgram(options_.stop_accel_m_per_s2));
    std::lock_guard lk(stop_->m);
    stop_->last_error.reset();
  } catch (const std::exception& e) {
    try {
      std::lock_guard lk(stop_->m);
      stop_->last_error = e.what();
    } catch (...) {
    }
  }
}

std::optional<std::string> UrRobot::lastStopError() const {
  std::lock_guard lk(stop_->m);
  return stop_->last_error;
}

void UrRobot::reconnect() {
  dashboard_.disconnect();
  const std::uint64_t seq = rtde_.latest() ? rtde_.latest()->sequence : 0;
  rtde_.reconnect();
  rtde_.waitForNext(seq, options_.io_timeout);
}

}  // namespace aecal::ur
