#include "aecal/sim_servers/sim_controller.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>

#include "aecal/core/error.hpp"
#include "aecal/core/ur_pose.hpp"
#include "aecal/sim_servers/ur5_kinematics.hpp"
#include "aecal/ur/dashboard.hpp"

namespace aecal::sim_servers {
namespace {

std::array<double, 6> toArray(const Eigen::Matrix<double, 6, 1>& v) {
  std::array<double, 6> a{};
  for (std::size_t i = 0; i < 6; ++i) a[i] = v[static_cast<int>(i)];
  return a;
}

Eigen::Matrix<double, 6, 1> toVector(const std::array<double, 6>& a) {
  Eigen::Matrix<double, 6, 1> v;
  for (std::size_t i = 0; i < 6; ++i) v[static_cast<int>(i)] = a[i];
  return v;
}

}  // namespace

/// The runner's view of the controller; every call comes with SimController::m_ held (the
/// runner only runs inside advanceLocked / runProgram).
class SimController::ScriptHost final : public urscript::Host {
 public:
  explicit ScriptHost(SimController& c) : c_(c) {}
  double nowS() const override { return c_.world_->nowS(); }
  double cycleS() const override { return 1.0 / c_.maxFrequencyHz(); }
  void move(const MoveCommand& m) override { c_.startMoveLocked(m); }
  bool moving() const override { return c_.world_->robot().isMoving(); }
  double inputRegister(char kind, int i) const override {
    const auto k = static_cast<std::size_t>(i);
    if (kind == 'i') return c_.input_int_[k];
    if (kind == 'f') return c_.input_double_[k];
    return static_cast<double>((c_.input_bits_ >> k) & 1u);
  }
  double outputRegister(char kind, int i) const override {
    const auto k = static_cast<std::size_t>(i);
    if (kind == 'i') return c_.output_int_[k];
    if (kind == 'f') return c_.output_double_[k];
    return static_cast<double>((c_.output_bits_ >> k) & 1u);
  }
  void setOutputRegister(char kind, int i, double v) override {
    const auto k = static_cast<std::size_t>(i);
    if (kind == 'i') {
      c_.output_int_[k] = static_cast<std::int32_t>(v);
    } else if (kind == 'f') {
      c_.output_double_[k] = v;
    } else {
      const std::uint64_t bit = std::uint64_t{1} << k;
      c_.output_bits_ = v != 0 ? (c_.output_bits_ | bit) : (c_.output_bits_ & ~bit);
    }
  }
  void setWatchdog(const std::string& variable, double hz, const std::string& action) override {
    if (!ur::rtde::inputVariableType(variable)) {
      throw InvalidArgument("rtde_set_watchdog: '" + variable + "' is not an RTDE input");
    }
    c_.watchdog_ = Watchdog{variable, action, 1.0 / hz, std::nullopt};
  }
  std::array<double, 6> actualTcpPose() override {
    return toArray(toUrPose(c_.world_->robot().truePose()));
  }
  std::array<double, 6> targetTcpPose() override {
    return toArray(toUrPose(c_.world_->robot().commandedPose()));
  }
  std::array<double, 6> actualQ() override { return c_.last_q_; }
  std::array<double, 6> poseOfJoints(const std::array<double, 6>& q) override {
    return toArray(toUrPose(ur5Forward(q)));
  }
  void textMessage(const std::string& text) override { c_.program_messages_.push_back(text); }

 private:
  SimController& c_;
};

SimController::SimController(sim::SimConfig config, SimControllerOptions options)
    : options_(options),
      world_(std::make_unique<sim::World>(std::move(config))),
      boot_(std::chrono::steady_clock::now()),
      host_(std::make_unique<ScriptHost>(*this)),
      runner_(*host_) {
  if (!std::isfinite(options_.time_scale) || options_.time_scale <= 0 ||
      options_.time_scale > 100) {
    throw InvalidArgument("SimControllerOptions::time_scale is " +
                          std::to_string(options_.time_scale) + "; use a value in (0, 100]");
  }
  if (!(options_.unlock_delay_s >= 0)) {
    throw InvalidArgument("SimControllerOptions::unlock_delay_s must be >= 0");
  }
  last_pose_ = world_->robot().truePose();
  last_pose_t_s_ = world_->nowS();
}

double SimController::simTimeAt(std::chrono::steady_clock::time_point t) const {
  return std::chrono::duration<double>(t - boot_).count() * options_.time_scale;
}

std::chrono::steady_clock::time_point SimController::wallTimeOf(double t_s) const {
  return boot_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(t_s / options_.time_scale));
}

double SimController::maxFrequencyHz() const {
  return options_.e_series ? ur::rtde::kESeriesMaxFrequencyHz : ur::rtde::kCb3MaxFrequencyHz;
}

ur::rtde::ControllerVersion SimController::controllerVersion() const {
  return options_.e_series ? ur::rtde::ControllerVersion{5, 11, 1, 108318}
                           : ur::rtde::ControllerVersion{3, 15, 7, 106331};
}

ControllerSnapshot SimController::snapshot() {
  return snapshotAt(simTimeAt(std::chrono::steady_clock::now()));
}

ControllerSnapshot SimController::snapshotAt(double t_s) {
  std::lock_guard lk(m_);
  advanceLocked(t_s);
  return snapshotLocked();
}

SimController::~SimController() = default;

void SimController::advanceLocked(double t_s) {
  sim::World& w = *world_;
  sim::SimRobot& r = w.robot();
  // Step event to event (move end, a thread's sync() or sleep, the watchdog's deadline) so a
  // program's next statement runs when it is due, however coarse the callers' time steps are.
  // A scheduled protective stop is a World event: it strikes at its time whoever advances the
  // clock (an in-process SimAeSensor::read runs the World a frame ahead of the RTDE stream).
  for (int guard = 0; guard < 10000000 && w.nowS() < t_s; ++guard) {
    stepProgramLocked();
    const double now = w.nowS();
    double to = t_s;
    if (const auto end = r.moveEndS(); end && *end > now) to = std::min(to, *end);
    if (const auto wake = runner_.nextWakeS(); wake && *wake > now) to = std::min(to, *wake);
    if (watchdog_ && watchdog_->last_kick_s && runner_.running() && !runner_.paused()) {
      const double due = *watchdog_->last_kick_s + watchdog_->period_s;
      if (due > now) to = std::min(to, due);
    }
    w.advanceS(std::max(0.0, to - now));
    checkWatchdogLocked();
    if (!(to > now)) break;
  }
  stepProgramLocked();
}

void SimController::checkWatchdogLocked() {
  if (!watchdog_ || !watchdog_->last_kick_s || !runner_.running() || runner_.paused()) return;
  if (world_->nowS() < *watchdog_->last_kick_s + watchdog_->period_s - 1e-9) return;
  // The RTDE client stopped updating the watched input: the controller acts as told.
  program_messages_.push_back("RTDE watchdog: " + watchdog_->variable + " not updated for " +
                              std::to_string(watchdog_->period_s) + " s; program " +
                              (watchdog_->action == "STOP" ? "stopped" : "paused"));
  if (watchdog_->action == "PAUSE") {
    runner_.pause();
  } else if (watchdog_->action == "STOP") {
    runner_.stop();
    world_->robot().stop();
    watchdog_.reset();
  } else {
    watchdog_->last_kick_s = world_->nowS();  // IGNORE
  }
}

void SimController::stepProgramLocked() {
  if (!runner_.running()) return;
  const RobotState state = world_->robot().state();
  if (state == RobotState::ProtectiveStop || state == RobotState::EmergencyStop ||
      state == RobotState::Disconnected || robot_mode_ != ur::rtde::robot_mode::kRunning) {
    last_script_error_ = "program '" + runner_.name() +
                         "' stopped at t = " + std::to_string(world_->nowS()) + " s: " +
                         (state == RobotState::ProtectiveStop  ? "protective stop"
                          : state == RobotState::EmergencyStop ? "emergency stop"
                          : state == RobotState::Disconnected  ? "controller connection lost"
                                                               : "the arm is not running");
    program_messages_.push_back(*last_script_error_);
    runner_.stop();
    watchdog_.reset();
    return;
  }
  runner_.step();
  if (auto e = runner_.takeError()) {
    last_script_error_ = *e;
    program_messages_.push_back(*e);
  }
  if (!runner_.running()) watchdog_.reset();
}

void SimController::startMoveLocked(const MoveCommand& c) {
  sim::SimRobot& r = world_->robot();
  if (c.kind == MoveCommand::Kind::Stopl || c.kind == MoveCommand::Kind::Stopj) {
    r.stop();
    return;
  }
  const Eigen::Isometry3d target = fromUrPose(toVector(c.pose));
  MoveLimits lim = r.defaultLimits();
  if (c.kind == MoveCommand::Kind::Movel) {
    const bool pure_rotation = (target.translation() - r.truePose().translation()).norm() < 1e-3;
    if (pure_rotation) {
      // UR reads a and v of a pure-rotation movel as rad/s^2 and rad/s.
      if (c.v > 0) lim.angular_speed_rad_per_s = c.v;
    } else {
      if (c.v > 0) lim.speed_mm_per_s = c.v * 1000.0;
      if (c.a > 0) lim.accel_mm_per_s2 = c.a * 1000.0;
      // The orientation follows the linear profile on a UR: do not let the rotation limit
      // stretch the move.
      lim.angular_speed_rad_per_s = 10.0;
    }
  }
  // The speed slider scales the program's time: v by s, a by s^2.
  const double slider = std::max(speed_slider_fraction_, 0.01);
  lim.speed_mm_per_s *= slider;
  lim.accel_mm_per_s2 *= slider * slider;
  lim.angular_speed_rad_per_s *= slider;
  r.beginMove(target, lim);  // throws for a refused move: the runner ends the program
}

ControllerSnapshot SimController::snapshotLocked() {
  sim::World& w = *world_;
  sim::SimRobot& r = w.robot();
  ControllerSnapshot s;
  s.t_s = w.nowS();
  s.speed_slider_fraction = speed_slider_fraction_;
  s.digital_output_bits = digital_output_bits_;
  s.standard_analog_output = standard_analog_output_;
  s.actual_q = last_q_;
  const RobotState state = r.state();
  if (state == RobotState::Disconnected) {
    s.connection_lost = true;
    s.actual_tcp_pose = toArray(toUrPose(r.truePose()));
    return s;
  }
  const Eigen::Isometry3d true_pose = r.truePose();
  Eigen::Isometry3d reported = true_pose;
  try {
    reported = r.pose();
  } catch (const Error&) {
    s.connection_lost = true;
  }
  s.actual_tcp_pose = toArray(toUrPose(reported));
  // Joints from the reported pose (the flange: no TCP offset), the branch nearest the last
  // one so q moves continuously; out of the UR5's reach q keeps its last value.
  if (const auto q = ur5InverseNearest(reported, last_q_)) last_q_ = *q;
  s.actual_q = last_q_;
  s.target_tcp_pose = toArray(toUrPose(r.commandedPose()));
  if (r.isMoving()) {
    const Eigen::Vector3d dir = r.commandedPose().translation() - true_pose.translation();
    const double speed_m = r.linearSpeedMmPerS() / 1000.0;
    const Eigen::Vector3d v =
        dir.norm() > 1e-9 ? Eigen::Vector3d(dir.normalized() * speed_m) : Eigen::Vector3d::Zero();
    const double dt = s.t_s - last_pose_t_s_;
    if (dt > 1e-4) {
      const Eigen::AngleAxisd d(last_pose_.linear().transpose() * true_pose.linear());
      const Eigen::Vector3d w_base = last_pose_.linear() * (d.axis() * d.angle() / dt);
      angular_speed_ = {w_base.x(), w_base.y(), w_base.z()};
    }
    s.actual_tcp_speed = {
        v.x(), v.y(), v.z(), angular_speed_[0], angular_speed_[1], angular_speed_[2]};
  } else {
    angular_speed_ = {};
  }
  if (s.t_s - last_pose_t_s_ > 1e-4) {
    last_pose_ = true_pose;
    last_pose_t_s_ = s.t_s;
  }
  if (state == RobotState::ProtectiveStop) {
    if (!protective_stop_since_s_) {
      // A scheduled stop struck at its own time, maybe before this snapshot.
      const bool scheduled = protective_stop_at_s_ && *protective_stop_at_s_ <= s.t_s;
      protective_stop_since_s_ = scheduled ? *protective_stop_at_s_ : s.t_s;
      if (scheduled) protective_stop_at_s_.reset();
      // As a controller logs it (a text message on the primary interface); the time is the
      // World's for a scheduled stop, else when this snapshot first saw it.
      char when[32];
      std::snprintf(when, sizeof when, "%.3f", *protective_stop_since_s_);
      program_messages_.push_back(std::string("Protective stop at t = ") + when + " s" +
                                  (scheduled ? " (scheduled fault)" : ""));
    }
    s.safety_mode = ur::rtde::safety_mode::kProtectiveStop;
    s.safety_status_bits =
        ur::rtde::safety_bit::kProtectiveStopped | ur::rtde::safety_bit::kStoppedDueToSafety;
  } else if (state == RobotState::EmergencyStop) {
    s.safety_mode = ur::rtde::safety_mode::kRobotEmergencyStop;
    s.safety_status_bits = ur::rtde::safety_bit::kRobotEmergencyStopped |
                           ur::rtde::safety_bit::kEmergencyStopped |
                           ur::rtde::safety_bit::kStoppedDueToSafety;
  } else {
    protective_stop_since_s_.reset();
  }
  s.robot_mode = robot_mode_;
  s.output_int = output_int_;
  s.input_int = input_int_;
  s.output_double = output_double_;
  s.input_double = input_double_;
  s.output_bits = output_bits_;
  s.input_bits = input_bits_;
  s.program_name = runner_.name();
  s.program_paused = runner_.paused();
  s.runtime_state = runner_.paused()                    ? ur::rtde::runtime_state::kPaused
                    : runner_.running() || r.isMoving() ? ur::rtde::runtime_state::kPlaying
                                                        : ur::rtde::runtime_state::kStopped;
  return s;
}

bool SimController::runProgram(const std::string& text) {
  std::lock_guard lk(m_);
  advanceLocked(simTimeAt(std::chrono::steady_clock::now()));
  const auto reject = [&](std::string why) {
    last_script_error_ = std::move(why);
    program_messages_.push_back(*last_script_error_);
    ++rejected_;
    return false;
  };
  if (!options_.remote_control) {
    return reject("program ignored: the controller is in local control");
  }
  urscript::Program program;
  try {
    program = urscript::parseProgram(text);
  } catch (const ParseError& e) {
    return reject(e.what());
  }
  if (robot_mode_ != ur::rtde::robot_mode::kRunning) {
    return reject(std::string("program '") + program.name + "' not started: the robot mode is " +
                  ur::dashboard::robotModeName(robot_mode_) +
                  "; power on and release the brakes (dashboard 'power on', 'brake release')");
  }
  ++accepted_;
  // A new program replaces the running one, as on the secondary interface.
  sim::SimRobot& r = world_->robot();
  if (r.isMoving()) r.stop();
  watchdog_.reset();
  runner_.start(std::move(program));
  stepProgramLocked();
  return true;
}

std::vector<std::string> SimController::takeProgramMessages() {
  std::lock_guard lk(m_);
  return std::exchange(program_messages_, {});
}

bool SimController::setInputRegister(std::string_view name, double value) {
  const auto number = [&](std::string_view prefix, int first) -> std::optional<std::size_t> {
    if (!name.starts_with(prefix)) return std::nullopt;
    int n = -1;
    const auto digits = name.substr(prefix.size());
    const auto res = std::from_chars(digits.data(), digits.data() + digits.size(), n);
    if (res.ec != std::errc() || res.ptr != digits.data() + digits.size()) return std::nullopt;
    n -= first;
    if (n < 0 || n > (first == 64 ? 63 : 47)) return std::nullopt;
    return static_cast<std::size_t>(n);
  };
  std::lock_guard lk(m_);
  if (const auto i = number("input_int_register_", 0)) {
    input_int_[*i] = static_cast<std::int32_t>(value);
  } else if (const auto d = number("input_double_register_", 0)) {
    input_double_[*d] = value;
  } else if (const auto b = number("input_bit_register_", 64)) {
    const std::uint64_t bit = std::uint64_t{1} << *b;
    input_bits_ = value != 0 ? (input_bits_ | bit) : (input_bits_ & ~bit);
  } else {
    return false;
  }
  if (watchdog_ && watchdog_->variable == name) {
    // Kicked at the controller's current time (not wall time: the world may run ahead).
    watchdog_->last_kick_s = std::max(world_->nowS(), simTimeAt(std::chrono::steady_clock::now()));
  }
  return true;
}

std::optional<std::string> SimController::lastScriptError() const {
  std::lock_guard lk(m_);
  return last_script_error_;
}

std::uint64_t SimController::programsAccepted() const {
  std::lock_guard lk(m_);
  return accepted_;
}

std::uint64_t SimController::programsRejected() const {
  std::lock_guard lk(m_);
  return rejected_;
}

void SimController::setSpeedSliderFraction(double fraction) {
  if (std::isnan(fraction)) return;
  std::lock_guard lk(m_);
  speed_slider_fraction_ = std::clamp(fraction, 0.0, 1.0);
}

void SimController::setDigitalOutputs(std::uint64_t mask, std::uint64_t values) {
  std::lock_guard lk(m_);
  digital_output_bits_ = (digital_output_bits_ & ~mask) | (values & mask);
}

void SimController::setStandardAnalogOutput(int index, double value) {
  if (index < 0 || index > 1) {
    throw InvalidArgument("standard analog output " + std::to_string(index) +
                          " does not exist; a UR controller has outputs 0 and 1");
  }
  if (std::isnan(value)) return;
  std::lock_guard lk(m_);
  standard_analog_output_[static_cast<std::size_t>(index)] = std::clamp(value, 0.0, 1.0);
}

void SimController::protectiveStop() {
  std::lock_guard lk(m_);
  world_->robot().triggerProtectiveStop();
  runner_.stop();
  watchdog_.reset();
  protective_stop_since_s_ = world_->nowS();
}

void SimController::scheduleProtectiveStop(double t_s) {
  if (!std::isfinite(t_s) || t_s < 0) {
    throw InvalidArgument("protective stop time " + std::to_string(t_s) +
                          " s: give a simulated time >= 0");
  }
  std::lock_guard lk(m_);
  // Scheduled in the World, so it strikes at t_s exactly even when another path (the AE
  // board's frame reads) advances the clock past it; advancing here alone missed it.
  world_->addFault(sim::Fault::byTime(sim::FaultKind::ProtectiveStop, t_s));
  protective_stop_at_s_ = t_s;
}

void SimController::scheduleProtectiveStopInMove(std::uint64_t n, double at_fraction) {
  if (n == 0) throw InvalidArgument("protective stop move number: count moves from 1");
  if (!(at_fraction >= 0 && at_fraction <= 1)) {
    throw InvalidArgument("protective stop at_fraction " + std::to_string(at_fraction) +
                          ": give a fraction of the move's duration in [0, 1]");
  }
  std::lock_guard lk(m_);
  sim::Fault f =
      sim::Fault::byCount(sim::FaultKind::ProtectiveStop, world_->robot().movesAccepted() + n - 1);
  f.at_fraction = at_fraction;
  world_->addFault(f);
}

std::string SimController::unlockProtectiveStop() {
  std::lock_guard lk(m_);
  advanceLocked(simTimeAt(std::chrono::steady_clock::now()));
  sim::SimRobot& r = world_->robot();
  if (r.state() == RobotState::ProtectiveStop) {
    const double since = protective_stop_since_s_.value_or(world_->nowS());
    if (world_->nowS() - since < options_.unlock_delay_s) {
      return "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of "
             "protective stop before unlocking";
    }
    r.unlockProtectiveStop();
    protective_stop_since_s_.reset();
  }
  return "Protective stop releasing";
}

}  // namespace aecal::sim_servers
