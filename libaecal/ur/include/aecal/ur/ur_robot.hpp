#pragma once
/// \file
/// UrRobot: the aecal::Robot interface on a real Universal Robots controller. Poses come from the
/// RTDE stream (actual_TCP_pose), moves go out as URScript `movel` programs on the secondary
/// interface, and completion, protective stops and e-stops are read back from the same RTDE
/// stream. Units are converted at this boundary only: the library's base_T_tool [mm] <-> UR's
/// p[x, y, z, rx, ry, rz] [m, rotation vector rad] (core/ur_pose.hpp). startMove sends the same
/// program without waiting for the motion, and poseAt pairs a sensor reading with the stream's
/// pose at the reading's time (docs/hardware.md "Search while moving on a UR").

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "aecal/core/devices.hpp"
#include "aecal/core/motion.hpp"
#include "aecal/ur/dashboard.hpp"
#include "aecal/ur/pose_history.hpp"
#include "aecal/ur/rtde_client.hpp"
#include "aecal/ur/urscript.hpp"

namespace aecal::ur {

struct UrRobotOptions {
  std::string host = "127.0.0.1";
  std::uint16_t rtde_port = rtde::kDefaultPort;
  std::uint16_t secondary_port = urscript::kSecondaryPort;
  std::uint16_t dashboard_port = dashboard::kDefaultPort;
  /// RTDE output frequency [Hz]; 0 = the controller's maximum (125 Hz CB3, 500 Hz e-Series).
  double rtde_frequency_hz = 0.0;
  /// Connect and request deadline of each interface.
  std::chrono::milliseconds io_timeout{2000};
  /// A move is complete when the reported pose is this close to the target [mm]: 5x the UR5's
  /// 0.1 mm repeatability, so a good move always passes and a stopped one does not.
  double position_tolerance_mm = 0.5;
  /// ... and this close in orientation [rad] (0.2 deg).
  double rotation_tolerance_rad = 0.0035;
  /// ... and the tool is slower than this [mm/s] (a reported-pose noise of 0.03 mm at 125 Hz
  /// differentiates to a few mm/s at most; controllers report filtered speeds near 0).
  double settled_speed_mm_per_s = 1.0;
  /// ... and rotating slower than this [rad/s].
  double settled_angular_speed_rad_per_s = 0.01;
  /// Deceleration of stop() [m/s^2].
  double stop_accel_m_per_s2 = 1.2;
  /// If the controller has not started the program this long after it was sent and the arm is
  /// not at the target, the move fails (program rejected: not in remote control, syntax) [s].
  double program_start_timeout_s = 2.0;
  /// Stamps the pose history of poseAt: the clock the AE reader stamps AeReading::t_s with
  /// (SerialAeOptions::clock). Not owned; must outlive the robot; its nowS() is called on the
  /// RTDE thread. nullptr: seconds of std::chrono::steady_clock since its epoch, the default
  /// of SerialAeSensor and aecal::SteadyClock.
  const Clock* clock = nullptr;
  /// How much of the RTDE stream poseAt keeps [s]: a sweep pairs each frame within tens of ms
  /// of its receipt; 2 s of samples also fix the clock mapping's rate (pose_history.hpp).
  double pose_history_s = 2.0;
};

/// See file comment. moveTo (or startMove / moveInProgress) and stop may be called from
/// different threads (stop interrupts a move, which then fails with RobotStopError); poseAt
/// from any thread.
class UrRobot final : public Robot {
 public:
  /// Connects the RTDE stream (throws as RtdeClient::connect). The dashboard connects on first
  /// use; URScript opens one connection per program.
  explicit UrRobot(UrRobotOptions options);
  ~UrRobot() override;

  /// Reported tooltip pose base_T_tool [mm] from the newest RTDE sample (waits up to
  /// io_timeout for the first one). ConnectionError when the stream is lost.
  Eigen::Isometry3d pose() override;
  /// Send `movel` and block until the RTDE stream shows the program ended, the tool at rest and
  /// the pose within tolerance of the target. Effective deadline: the smaller of `timeout` and
  /// 1.5 x the trapezoidal motion time + 2 s (program start and settling). Throws
  /// RobotStopError (protective stop, safeguard stop, e-stop, robot not running, move ended
  /// short of the target, stop()), ConnectionError (stream lost), TimeoutError (deadline; the
  /// arm is then stopped), InvalidArgument (non-finite target or limits).
  void moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
              std::chrono::milliseconds timeout) override;
  /// The fast search's move (Robot::startMove): the same checks and `movel` program as moveTo
  /// (moveTo's errors), sent without waiting for the motion. If a program still runs (the
  /// `stopl` of stop() after a previous sweep), it first waits for it to end, at most
  /// program_start_timeout_s; then it returns once the RTDE stream shows the new program
  /// playing or the tool moving (IoError after program_start_timeout_s, as moveTo), so that
  /// moveInProgress() reads this program's state. Returns true.
  bool startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) override;
  bool supportsStartMove() const override { return true; }
  /// True while the program startMove sent runs or the tool moves (the newest RTDE sample).
  /// False once it ended on the target, after stop(), or at a safety stop (state() then says
  /// ProtectiveStop / EmergencyStop). Throws ConnectionError (stream lost), RobotStopError
  /// (the program ended short of the target without a safety stop, as moveTo) and
  /// TimeoutError (1.5 x the motion time + 2 s passed; the arm is then stopped).
  bool moveInProgress() override;
  /// The pose of the RTDE stream at `t_s` on UrRobotOptions::clock (Robot::poseAt): each sample
  /// stamped with the lower envelope of its receipt against the controller's `timestamp`
  /// (pose_history.hpp), translation linear and rotation slerp between the two samples around
  /// `t_s`. A `t_s` past the newest sample waits for the stream to pass it, at most 50 ms.
  /// nullopt before the history (older than pose_history_s), with the stream lost, or past it.
  std::optional<Eigen::Isometry3d> poseAt(double t_s) override;
  /// Send `stopl`. Never throws (a failure to send is recorded in lastStopError()).
  void stop() noexcept override;
  /// From the newest RTDE sample: Disconnected (no stream), EmergencyStop, ProtectiveStop
  /// (protective or safeguard stop), Moving (program running or tool moving), else Ready.
  RobotState state() override;
  /// "UR at 192.0.2.10".
  std::string name() const override;

  /// Drop every connection and redo the whole RTDE setup (negotiation, recipe, start).
  void reconnect();
  /// The RTDE client (stream statistics, raw samples).
  RtdeClient& rtde() { return rtde_; }
  /// The dashboard client (robot mode, safety status, remote control, unlock).
  DashboardClient& dashboard() { return dashboard_; }
  /// Dashboard "unlock protective stop": only when the user asked for it.
  void unlockProtectiveStop() { dashboard_.unlockProtectiveStop(); }
  /// Dashboard "is in remote control".
  bool isInRemoteControl() { return dashboard_.isInRemoteControl(); }
  /// Why the last stop() could not be sent, if it could not.
  std::optional<std::string> lastStopError() const;

 private:
  RtdeSample sampleOrThrow();
  struct MovePlan;
  /// moveTo's and startMove's checks, speeds and program.
  MovePlan planMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits);
  UrRobotOptions options_;
  /// The stamped pose stream (before rtde_: its io thread feeds it until rtde_ is destroyed).
  struct History;
  std::unique_ptr<History> history_;
  RtdeClient rtde_;
  DashboardClient dashboard_;
  ScriptClient script_;
  struct StopState;
  std::unique_ptr<StopState> stop_;
  struct ActiveMove;
  std::unique_ptr<ActiveMove> active_;  ///< the move startMove began, until it ends
};

/// aecal::trapezoidDurationS (core/motion.hpp), declared here until 0.2 (CHANGELOG.md).
using aecal::trapezoidDurationS;

}  // namespace aecal::ur
