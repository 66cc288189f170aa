#pragma once
/// \file
/// The simulated world: a UR5-like arm holding a linear probe over a water tank with an AE
/// element at P, an optical tracker watching a marker on the probe, and the in-process devices
/// (SimClock, SimRobot, SimAeSensor, SimTracker) that implement
/// the core device interfaces so the collection engine drives them exactly as it drives the
/// hardware. Time advances only by the motion and reading model, never by sleeping.
///
/// Frames: base (robot base), tool (tooltip/TCP), image (docs/math.md). The true calibration is
/// X_true = tool_T_image_true; the AE is at P_base. Every random draw comes from one seeded
/// std::mt19937_64: the same SimConfig (seed included) and the same call sequence give the same
/// run bit for bit.
///
/// Thread safety: every public member locks the World's (recursive) mutex, so a loopback
/// server may advance time on one thread while others query poses and readings.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/core/dataset.hpp"
#include "aecal/core/devices.hpp"
#include "aecal/core/probe.hpp"
#include "aecal/core/teach.hpp"
#include "aecal/sim/config.hpp"
#include "aecal/sim/faults.hpp"

namespace aecal::sim {

class World;
struct WorldState;

/// What the simulator knew when it produced a reading (ground truth beside every reading).
struct ReadingTruth {
  double t_s = 0.0;  ///< simulated time of the frame [s]
  Eigen::Isometry3d base_T_tool_true = Eigen::Isometry3d::Identity();  ///< executed pose [mm]
  Eigen::Vector3d p_image_true = Eigen::Vector3d::Zero();  ///< AE in the image, y elevational [mm]
  int nearest_element = 0;            ///< 1-based element with the shortest time of flight
  double tof_samples = 0.0;           ///< exact one-way time of flight [samples]
  double jitter_samples = 0.0;        ///< trigger jitter drawn for this frame [samples]
  double beam_angle_rad = 0.0;        ///< angle between the beam and the AE axis [rad]
  double elevational_sigma_mm = 0.0;  ///< beam width sigma(z) at the AE's depth [mm]
  double tc_expected = 0.0;           ///< TC before counting noise and threshold [counts]
  std::string fault;                  ///< "" for a clean reading, "garbage" or "stuck"
  /// X_true at the time of the reading (changes with World::remount()).
  Eigen::Isometry3d tool_T_image_true = Eigen::Isometry3d::Identity();
  Eigen::Vector3d P_base = Eigen::Vector3d::Zero();  ///< the AE in the base [mm]
  double sos_true_m_per_s = 0.0;                     ///< speed of sound of the water [m/s]
  double sos_assumed_m_per_s = 0.0;  ///< speed of sound the localisation assumes [m/s]
};

/// The tooltip poses a user would teach (paper, "Robot motion's definition") and the probe
/// offset they would measure with a ruler. Poses are base_T_tool [mm].
struct TaughtPoses {
  /// O: the probe looks down at the AE from one side (AE ~elevation_offset_mm off the image
  /// plane, roughly in line laterally, image z roughly down), with small placement errors.
  Eigen::Isometry3d base_T_tool_O = Eigen::Isometry3d::Identity();
  /// Px: O translated ~axis_length_mm along the image's lateral axis (with direction error).
  Eigen::Isometry3d base_T_tool_Px = Eigen::Isometry3d::Identity();
  /// Py: O translated ~axis_length_mm along the image's elevational axis (with direction error).
  Eigen::Isometry3d base_T_tool_Py = Eigen::Isometry3d::Identity();
  /// Measured probe offset: image origin in the tool frame [mm], a few mm off X_true's.
  Eigen::Vector3d tool_t_image_offset = Eigen::Vector3d::Zero();
};

/// The world's clock: nowS() is simulated time; sleepForS() advances it (and with it the arm).
class SimClock final : public Clock {
 public:
  explicit SimClock(World& world) : world_(world) {}
  double nowS() const override;
  /// Advance simulated time by `duration_s` >= 0 (motion and scripted faults progress with it).
  void sleepForS(double duration_s) override;

 private:
  World& world_;
};

/// The simulated UR5. Blocking Robot interface plus a non-blocking motion API for real-time
/// servers (beginMove, World::advanceS, isMoving, truePose, stop).
class SimRobot final : public Robot {
 public:
  explicit SimRobot(World& world) : world_(world) {}

  // --- Robot interface ---------------------------------------------------------------------
  /// Reported pose: executed pose + noise (pose_noise_mm, pose_noise_deg per axis). Throws
  /// ConnectionError while disconnected.
  Eigen::Isometry3d pose() override;
  /// The program start (robot.program_start_s), beginMove, then simulated time advances by the
  /// motion time and the settle time. Throws
  /// RobotStopError (workspace refusal, protective stop before or during the move),
  /// ConnectionError (connection lost before or during), TimeoutError if motion + settle would
  /// exceed `timeout` (time advances by `timeout`, the arm is stopped where it is).
  void moveTo(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits,
              std::chrono::milliseconds timeout) override;
  /// Robot::startMove: the program start (robot.program_start_s of simulated time, the arm
  /// still), then beginMove; returns with the arm moving. Throws like beginMove, and
  /// RobotStopError / ConnectionError if a fault strikes during the program start.
  bool startMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) override;
  /// isMoving().
  bool moveInProgress() override { return isMoving(); }
  bool supportsStartMove() const override { return true; }
  /// Stop now. The deceleration ramp (at most v^2 / 2a, 2.5 mm at the defaults) is not modelled:
  /// the arm stops where it is.
  void stop() noexcept override;
  RobotState state() override;
  std::string name() const override { return "sim UR5"; }

  // --- non-blocking motion API --------------------------------------------------------------
  /// Start a linear move to `base_T_tool` (executed within the repeatability) from wherever the
  /// arm is. Returns at once; time advances with World::advanceS. Translation and rotation
  /// follow one trapezoidal profile in time, that of the slower of the two. A move while moving
  /// replaces the current one (velocity continuity is not modelled). Throws RobotStopError for
  /// a target outside the workspace (the arm enters ProtectiveStop) or while in protective stop,
  /// ConnectionError while disconnected, InvalidArgument for non-positive limits.
  void beginMove(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits);
  /// Motion time [s] of a move from the current executed pose to `base_T_tool` with `limits`
  /// (without settle time and slow-controller factor).
  double motionTimeS(const Eigen::Isometry3d& base_T_tool, const MoveLimits& limits) const;
  /// True while a move is in progress.
  bool isMoving() const;
  /// True when not moving and at least settle_s has passed since the last move ended.
  bool isSettled() const;
  /// Simulated time at which the current move ends [s] (std::nullopt when not moving).
  std::optional<double> moveEndS() const;
  /// The executed (true) pose now, without reporting noise [mm].
  Eigen::Isometry3d truePose() const;
  /// The commanded target of the last accepted move.
  Eigen::Isometry3d commandedPose() const;
  /// Tool speed now [mm/s] (0 when still).
  double linearSpeedMmPerS() const;
  /// The default limits from RobotConfig.
  MoveLimits defaultLimits() const;
  /// Whether `base_T_tool`'s position is inside the reach sphere and the user box; if not and
  /// `why` is given, a sentence saying which limit and by how much.
  bool inWorkspace(const Eigen::Isometry3d& base_T_tool, std::string* why = nullptr) const;

  // --- faults and set-up ----------------------------------------------------------------------
  void triggerProtectiveStop();  ///< stop now and enter ProtectiveStop
  void unlockProtectiveStop();   ///< ProtectiveStop -> Ready (no-op in other states)
  void disconnect();             ///< stop now and enter Disconnected until reconnect()
  void reconnect();              ///< Disconnected -> Ready (no-op otherwise)
  /// Put the arm at `base_T_tool` exactly, at once (set-up and tests; no motion, no noise).
  void setTruePose(const Eigen::Isometry3d& base_T_tool);
  /// Number of accepted moves so far (the count robot faults are scripted by).
  std::uint64_t movesAccepted() const;

 private:
  World& world_;
};

/// The simulated AE board.
class SimAeSensor final : public AeSensor {
 public:
  explicit SimAeSensor(World& world) : world_(world) {}
  /// Wait for the next frame (frame_period_s of simulated time) and return its reading, stamped
  /// with the World's time. Dropped frames are waited through; TimeoutError when `timeout` of
  /// simulated time passes without a line; IoError at once while unplugged.
  AeReading read(std::chrono::milliseconds timeout) override;
  /// The reading of the frame that ends at the World's current time, without waiting for the
  /// next one: the clock stays where it is. For a board paced by a wall clock (aecal-sim's pty
  /// board, sim_servers::simAeSource; docs/simulator.md "aecal-sim's AE timing"), whose frames
  /// must not run the World ahead of the RTDE stream. The same physics, faults and random draws
  /// per frame as read(); a dropped frame throws TimeoutError, an unplugged board IoError.
  AeReading readFrameEndingNow();
  std::string name() const override { return "sim AE"; }
  /// The simulated board has a sensitivity setting (docs/simulator.md "AE sensitivity").
  bool supportsSensitivity() const override { return true; }
  /// ae.sensitivity_min, _max, _step, _nominal.
  SensitivityRange sensitivityRange() const override;
  /// Takes effect at the next frame boundary (one frame_period_s of simulated time passes).
  /// Throws InvalidArgument (naming "sim AE") for a level outside the range or off the step,
  /// IoError while unplugged.
  void setSensitivity(double level) override;
  /// The current setting (ae.sensitivity_nominal until set).
  std::optional<double> sensitivity() const override;

  void unplug();  ///< the board disappears: read() throws IoError (end of file)
  void replug();  ///< and comes back
  bool plugged() const;
  /// Number of AE events so far (the count AE faults are scripted by).
  std::uint64_t framesSeen() const;

 private:
  World& world_;
};

/// The simulated optical tracker (docs/simulator.md "Tracker"): it streams the pose of the
/// marker on the probe in its own frame, tracker_T_marker = base_T_tracker^-1 base_T_tool
/// tool_T_marker, at tracker.rate_hz on the World's clock, with TrackerConfig's noise: an
/// accuracy error drawn once per still pose (per accepted move of the arm) and a jitter per
/// frame. Its draws come from a generator of its own (seeded from the World's seed), so a run
/// that never reads it is the run it was before the tracker existed.
class SimTracker final : public Tracker {
 public:
  explicit SimTracker(World& world) : world_(world) {}
  /// Waits for the stream's next frame (the first multiple of 1 / rate_hz of simulated time
  /// after now) and returns the marker's pose at that instant, moving arm or not, stamped with
  /// the World's time. TimeoutError after `timeout` of simulated time while hidden (hide()).
  TrackerSample read(std::chrono::milliseconds timeout) override;
  /// "ProbeToTracker", PlusServer's name for a probe's marker.
  std::string toolName() const override { return "ProbeToTracker"; }
  /// tracker.rate_hz once two frames were read, else 0.
  double rateHz() const override;
  std::string name() const override { return "sim tracker"; }

  /// One frame now, without waiting for the stream's clock or advancing the World's (noise as
  /// read()'s): what a server streaming the simulated tracker in wall time sends
  /// (aecal::igtl::TrackerServer). t_s < 0 while hidden (nothing to send).
  TrackerSample sampleNow();

  void hide();  ///< the marker leaves the tracker's view: read() times out
  void show();  ///< and comes back
  bool visible() const;
  /// Frames returned so far.
  std::uint64_t framesRead() const;
  /// The marker's true pose in the tracker frame now, without noise [mm].
  Eigen::Isometry3d truePose() const;

 private:
  World& world_;
};

/// The world: configuration, ground truth, devices, time, the random generator.
class World {
 public:
  /// Builds the world from `config` (validated; throws InvalidArgument naming a bad parameter).
  /// The arm starts at the taught origin pose O.
  explicit World(SimConfig config = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  SimClock& clock() { return clock_; }
  SimRobot& robot() { return robot_; }
  SimAeSensor& ae() { return ae_; }
  SimTracker& tracker() { return tracker_; }
  const SimConfig& config() const;

  /// Simulated time [s].
  double nowS() const;
  /// Advance simulated time by `dt_s` >= 0: moves progress, scripted faults strike.
  void advanceS(double dt_s);

  // --- ground truth -------------------------------------------------------------------------
  Eigen::Isometry3d trueToolTImage() const;  ///< X_true (changes with remount())
  Eigen::Vector3d trueAeBase() const;        ///< P [mm]
  double sosTrueMPerS() const;               ///< speed of sound of the water [m/s]
  double sosAssumedMPerS() const;            ///< config().probe.sos_m_per_s [m/s]
  /// X_true, P and the true SOS as the data model's GroundTruth.
  GroundTruth groundTruth() const;
  /// The marker on the probe, tool_T_marker (changes with remount(): the marker is rigid on
  /// the probe, so marker_T_image stays) [mm].
  Eigen::Isometry3d trueToolTMarker() const;
  /// The tracker's frame in the robot base, base_T_tracker [mm].
  Eigen::Isometry3d trueBaseTTracker() const;
  /// X in the marker frame, marker_T_image = tool_T_marker^-1 X_true (what a tracked
  /// calibration finds; constant under remount()) [mm].
  Eigen::Isometry3d trueMarkerTImage() const;
  /// The AE in the tracker frame, base_T_tracker^-1 P [mm].
  Eigen::Vector3d trueAeTracker() const;
  /// The AE in the current true image frame: (B_true X_true)^-1 P, y elevational [mm].
  Eigen::Vector3d aeInImageTrue() const;
  /// Truth behind the last reading read() returned (std::nullopt before the first).
  std::optional<ReadingTruth> lastReadingTruth() const;
  /// The noise-free reading physics for the arm at `base_T_tool_true` (no time, no draws):
  /// what a reading's ground truth would be there.
  ReadingTruth truthAt(const Eigen::Isometry3d& base_T_tool_true) const;
  /// The tooltip pose at which the AE appears at `p_image` (y may be non-zero) with the image
  /// oriented as `base_R_image`: base_T_image = (base_R_image, P - base_R_image p),
  /// base_T_tool = base_T_image X_true^-1.
  Eigen::Isometry3d toolPoseSeeing(const Eigen::Vector3d& p_image,
                                   const Eigen::Matrix3d& base_R_image) const;

  /// The user's taught poses and measured offset (drawn once at construction).
  const TaughtPoses& taught() const;
  /// What the simulated user teaches, as the collection engine and the teach file take it:
  /// O, the tooltip positions at Px and Py, the measured offset; base_up +z (the arm looks
  /// down into the tank).
  Teach teach() const;
  /// The probe as a user localises with it (Eq. 1-2): config().probe with the speed of sound
  /// of the water's temperature, waterSpeedOfSoundMPerS(water.temperature_c) (Marczak 1997),
  /// read off a thermometer, as `aecal collect --sim` does. The scanner's 1540 m/s would scale
  /// z by 1540 / 1482 (4 %, 0.8 mm at 20 mm depth) and bias X by as much. It differs from the
  /// true speed of sound only when water.sos_override_m_per_s is set.
  ProbeGeometry localisingProbe() const;

  /// Probe remount (paper Exp. I): X_true <- X_true * delta, delta a rigid change of
  /// |t| uniform in [remount_min_mm, remount_max_mm] and remount_deg about a random axis.
  /// Returns the new X_true.
  Eigen::Isometry3d remount();

  // --- faults -------------------------------------------------------------------------------
  void addFault(const Fault& fault);
  /// Remove every scripted fault (devices' manual states are unchanged).
  void clearFaults();

  /// The World's generator (for callers that want draws in the same deterministic stream).
  /// Not guarded by the World's mutex: use it from the thread that drives the World.
  std::mt19937_64& rng();

 private:
  friend class SimClock;
  friend class SimRobot;
  friend class SimAeSensor;
  friend class SimTracker;
  std::unique_ptr<WorldState> s_;
  SimClock clock_;
  SimRobot robot_;
  SimAeSensor ae_;
  SimTracker tracker_;
};

}  // namespace aecal::sim
