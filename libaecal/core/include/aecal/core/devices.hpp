#pragma once
/// \file
/// Device interfaces. The collection engine knows devices only through these; each has a real
/// adapter (aecal::serial_ae, aecal::ur), an in-process simulator device (aecal::sim) and, where
/// a test needs one, a fake. Calls block, take an explicit timeout, and fail with an exception
/// from the aecal::Error family whose message names the device and says what to do.

#include <chrono>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "aecal/core/error.hpp"
#include "aecal/core/probe.hpp"

namespace aecal {

/// Time source. The real one reads a steady clock and sleeps; the simulator's advances by its
/// motion and reading model and never sleeps, so the same engine code runs at bench speed and
/// thousands of times faster in simulation.
class Clock {
 public:
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  virtual ~Clock() = default;

  /// Seconds since an arbitrary, fixed epoch [s].
  virtual double nowS() const = 0;
  /// Let `duration_s` pass (a real clock sleeps; a simulated one advances) [s].
  virtual void sleepForS(double duration_s) = 0;
};

/// The AE board.
class AeSensor {
 public:
  AeSensor() = default;
  AeSensor(const AeSensor&) = delete;
  AeSensor& operator=(const AeSensor&) = delete;
  virtual ~AeSensor() = default;

  /// Block until the next valid reading (one US frame) or throw TimeoutError after `timeout`.
  /// AeReading::t_s is stamped on receipt with the sensor's clock.
  virtual AeReading read(std::chrono::milliseconds timeout) = 0;
  /// Human-readable device name used in messages ("/dev/ttyUSB0", "sim AE").
  virtual std::string name() const = 0;

  /// The settings of the board's sensitivity (receive gain / threshold), in the board's own
  /// units: higher is more sensitive (docs/collect.md "AE sensitivity").
  struct SensitivityRange {
    double min = 0;      ///< least sensitive setting [board units]
    double max = 0;      ///< most sensitive setting [board units]
    double step = 1;     ///< settings are min + k step; 0: any value in [min, max]
    double nominal = 0;  ///< the board's power-on setting [board units]
  };
  /// True if the program can set the sensitivity (setSensitivity); false (the default): it is
  /// set by hand on the board.
  virtual bool supportsSensitivity() const { return false; }
  /// The settings setSensitivity accepts. Throws InvalidArgument naming the device when the
  /// board has no sensitivity command.
  virtual SensitivityRange sensitivityRange() const { throw sensitivityUnsupported(); }
  /// Set the sensitivity to `level` [board units], in sensitivityRange(). Returns once the
  /// board took it: readings returned afterwards were taken with it. Throws InvalidArgument
  /// naming the device for a level outside the range or a board without the command, IoError /
  /// TimeoutError when the board does not acknowledge it.
  virtual void setSensitivity(double level) {
    (void)level;
    throw sensitivityUnsupported();
  }
  /// The setting the board has now (the last one set, else its nominal one) [board units];
  /// std::nullopt when unknown (no sensitivity command).
  virtual std::optional<double> sensitivity() const { return std::nullopt; }

 protected:
  /// The error of a sensitivity call on a board without the command.
  InvalidArgument sensitivityUnsupported() const {
    return InvalidArgument(name() +
                           ": this AE board has no sensitivity command; set the sensitivity on "
                           "the board by hand (docs/hardware.md \"AE sensitivity command\")");
  }
};

/// Controller-side state of the arm.
enum class RobotState {
  Ready,           ///< powered, brakes released, accepting motion
  Moving,          ///< executing a motion
  ProtectiveStop,  ///< stopped by the controller's safety system; needs unlocking
  EmergencyStop,   ///< e-stop pressed
  Disconnected,    ///< no stream from the controller
};

/// Human-readable name of a RobotState.
inline const char* toString(RobotState s) {
  switch (s) {
    case RobotState::Ready:
      return "ready";
    case RobotState::Moving:
      return "moving";
    case RobotState::ProtectiveStop:
      return "protective stop";
    case RobotState::EmergencyStop:
      return "emergency stop";
    case RobotState::Disconnected:
      return "disconnected";
  }
  return "unknown";
}

/// Limits of one linear (Cartesian) move of the tooltip.
struct MoveLimits {
  double speed_mm_per_s = 50.0;             ///< linear tool speed [mm/s]
  double accel_mm_per_s2 = 500.0;           ///< linear tool acceleration [mm/s^2]
  double angular_speed_rad_per_s = 0.5236;  ///< rotational tool speed [rad/s] (30 deg/s)
};

/// The robot arm holding the probe. Poses are base_T_tool in mm.
class Robot {
 public:
  Robot() = default;
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;
  virtual ~Robot() = default;

  /// Current tooltip pose in the base frame, as the controller reports it [mm].
  virtual Eigen::Isometry3d pose() = 0;
  /// Move linearly to `base_T_tool` and block until the arm has reached it and stopped.
  /// Throws RobotStopError if the controller stops the move (protective stop, workspace),
  /// ConnectionError if the controller is lost, TimeoutError after `timeout`.
  virtual void moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
                      std::chrono::milliseconds timeout) = 0;
  /// Start a linear move to `base_T_tool` and return without waiting for it, so that a sensor
  /// can be read while the arm moves (the fast search's sweep, docs/collect.md); pose() then
  /// reports the moving arm. False if this robot cannot (the default; use moveTo). Throws like
  /// moveTo for a move the controller refuses.
  virtual bool startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) {
    (void)base_T_tool;
    (void)limits;
    return false;
  }
  /// Whether startMove works on this robot (false: the default).
  virtual bool supportsStartMove() const { return false; }
  /// True while the move begun by startMove runs; false once it ended or was stopped (state()
  /// says whether a stop or a fault ended it).
  virtual bool moveInProgress() { return false; }
  /// The pose the controller reported at time `t_s`, on the clock that stamps this process's
  /// sensor readings (AeReading::t_s: the reader's Clock; steady_clock seconds by default),
  /// interpolated between the stream's samples. A reading taken while the arm moves is paired
  /// with where the arm was when the reading was taken (docs/collect.md "Search while moving").
  /// nullopt when this robot keeps no stamped history (the default: use pose()) or `t_s` is
  /// outside the history it keeps.
  virtual std::optional<Eigen::Isometry3d> poseAt(double t_s) {
    (void)t_s;
    return std::nullopt;
  }
  /// Stop any motion now (decelerating). Never throws.
  virtual void stop() noexcept = 0;
  /// Controller state.
  virtual RobotState state() = 0;
  /// Human-readable device name used in messages ("UR5 at 192.0.2.10", "sim UR5").
  virtual std::string name() const = 0;
};

/// One pose of a tracked tool as the tracker reported it.
struct TrackerSample {
  Eigen::Isometry3d tracker_T_marker = Eigen::Isometry3d::Identity();  ///< marker -> tracker [mm]
  double t_s = 0;  ///< receipt time on the reader's Clock [s]
};

/// An optical or EM tracker streaming the pose of one tool: the marker on the probe
/// (docs/collect.md "Tracked marker"). The adapter is an OpenIGTLink client (PlusServer's
/// TRANSFORM messages); the simulator has its own.
class Tracker {
 public:
  Tracker() = default;
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;
  virtual ~Tracker() = default;
  /// Block until the tool's next pose newer than the last one returned, or throw TimeoutError
  /// after `timeout` (the tool is out of view, or the stream stopped). TrackerSample::t_s is
  /// stamped on receipt with the tracker's clock.
  virtual TrackerSample read(std::chrono::milliseconds timeout) = 0;
  /// The tool's name in the stream ("ProbeToTracker").
  virtual std::string toolName() const = 0;
  /// The tool's message rate over the last second received (0 before two messages) [Hz].
  virtual double rateHz() const = 0;
  /// Human-readable device name used in messages ("PlusServer at 127.0.0.1:18944").
  virtual std::string name() const = 0;
};

}  // namespace aecal
