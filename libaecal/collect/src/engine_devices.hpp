#pragma once
// Private to the collection engine (engine.cpp): the robot (behind the safety checks) and the
// AE board as the engine uses them. Every device fault becomes a Pause naming the device and
// what to do, which run() journals and reports (docs/collect.md "Journal and resume").

#include <atomic>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/safety.hpp"
#include "aecal/core/devices.hpp"

namespace aecal::collect::detail {

/// Why run() stops: carried from deep inside a move or a read up to run().
struct Pause {
  Status status;
  std::string message;
  std::string what_to_do;
};

/// The devices of one Collector.
class EngineDevices {
 public:
  /// `options` must outlive this object (the engine's own copy).
  EngineDevices(Robot& robot, AeSensor& ae, const CollectOptions& options);

  GuardedRobot& robot() { return robot_; }
  const GuardedRobot& robot() const { return robot_; }
  const std::string aeName() const { return ae_.name(); }
  /// The caller's stop flag (Ctrl-C), polled before every move and read; null: none.
  void setStopFlag(const std::atomic<bool>* flag) { stop_flag_ = flag; }

  /// Pause{Interrupted} (the robot stopped) when the stop flag is set.
  void checkStop();
  /// Pause unless the controller is ready (protective stop, e-stop, disconnected).
  void ensureReady();
  /// A blocking move (GuardedRobot::moveTo with the options' limits and timeout).
  void move(const Eigen::Isometry3d& base_T_tool);
  /// A move the caller reads the AE during (Robot::startMove).
  void startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits);
  /// A move without the settle (the blended approach, docs/collect.md): startMove with the
  /// options' limits, then `clock` waits until the move has ended with the arm within 1 mm and
  /// 0.5 deg of the pose sent (polled every 2 ms from the start, a 500 Hz controller cycle);
  /// Pause{RobotTimeout} (the arm stopped) after options.move_timeout, and
  /// like move() for a fault or the stop flag. The robot must support startMove.
  void moveArriving(const Eigen::Isometry3d& base_T_tool, Clock& clock);
  bool moveInProgress();
  void stop() noexcept { robot_.stop(); }
  Eigen::Isometry3d pose();
  /// Robot::poseAt: the reported pose at `t_s` on the readings' clock, if the robot keeps a
  /// stamped stream.
  std::optional<Eigen::Isometry3d> poseAt(double t_s);
  /// Mean of options.pose_samples reported poses (translation mean, rotation re-orthonormalised):
  /// the controller streams its pose (UR: 500 Hz), each with noise; the mean of n has 1/sqrt(n).
  Eigen::Isometry3d averagedPose();
  /// The next valid AE frame (ES in [1, ntotal], DLY >= 0, TC >= 0), within
  /// options.max_invalid_readings attempts; Pause{ProbeMismatch} for a wrong element count.
  AeReading readValid();
  /// Notes the time between two consecutive AE frames of a sweep on the reader's clock [s].
  void noteFramePeriod(double dt_s);
  /// The board's frame period as the reader's clock sees it: the median of the last 64 noted
  /// over the whole collection (a property of the board, not of one search); 1/30 s before
  /// three were noted [s].
  double framePeriodS() const;

 private:
  [[noreturn]] void robotFault(const std::exception& e, bool during_move);
  /// The frame periods framePeriodS() takes its median of: the latest kFramePeriods.
  static constexpr std::size_t kFramePeriods = 64;
  static constexpr double kPollS = 0.002;  ///< moveArriving's poll period [s]
  /// moveArriving: the arm has arrived within this of the pose sent: 10 times a UR5's
  /// repeatability (0.1 mm) and far below the approach's 5 mm clearance margin [mm], [deg].
  static constexpr double kArrivedMm = 1.0;
  static constexpr double kArrivedDeg = 0.5;

  GuardedRobot robot_;
  AeSensor& ae_;
  const CollectOptions& opt_;
  const std::atomic<bool>* stop_flag_ = nullptr;
  std::vector<double> frame_periods_;  ///< noteFramePeriod's, oldest first
};

}  // namespace aecal::collect::detail
