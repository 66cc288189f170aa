#pragma once
/// \file
/// The automatic collection engine (paper, "Robot motion's definition"; docs/architecture.md "Data
/// flow"): teach -> initial X -> mid-plane search at O -> for every protocol target: plan
/// (Eq. 5/6, current X) -> safe approach -> adjust gap -> mid-plane search -> record to the
/// journal -> online estimate -> re-plan. It knows devices only through core/devices.hpp and
/// is synchronous on a Clock, so it runs at bench speed on hardware and in milliseconds on the
/// simulator.
///
/// Every fault ends run() with a Status saying what happened and what to do; the journal stays
/// valid, and a new Collector built from readJournal() (or run() called again on this one)
/// continues without repeating or losing an observation.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/collect/journal.hpp"
#include "aecal/collect/planner.hpp"
#include "aecal/collect/safety.hpp"
#include "aecal/collect/search.hpp"
#include "aecal/collect/sensitivity.hpp"
#include "aecal/collect/tracker.hpp"
#include "aecal/core/dataset.hpp"
#include "aecal/core/devices.hpp"
#include "aecal/core/motion.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/core/result.hpp"

namespace aecal::collect {

/// How a run ended.
enum class Status {
  Completed,       ///< every target recorded
  NotFound,        ///< the AE was not found within the search limit
  ProtectiveStop,  ///< the controller stopped the arm (or e-stop)
  ConnectionLost,  ///< the robot controller stopped answering
  RobotTimeout,    ///< a move did not finish in time
  AeSilent,        ///< the AE board sent nothing valid (unplugged, timeouts, garbage)
  MoveRefused,     ///< a planned move broke the workspace or speed limits; nothing was sent
  Interrupted,     ///< the caller's stop flag (Ctrl-C): robot stopped, journal closed
  ProbeMismatch,   ///< the AE board's element count is not the probe's (wrong probe geometry)
  TrackerLost,     ///< the tracker sent no pose of the tool in time (out of view, stream stopped)
  TrackerUnsteady,  ///< the tracked marker did not hold still while the arm did
};

/// "completed", "not found", ...
const char* toString(Status s);

/// What the engine is doing (for the progress line).
enum class Phase { Moving, Searching, Recording, Estimating };
const char* toString(Phase p);

/// Progress of a run, sent after every step worth showing.
struct Progress {
  std::size_t k = 0;         ///< observation being collected, 1-based (0: origin alignment)
  std::size_t n = 0;         ///< observations in the protocol
  std::size_t recorded = 0;  ///< observations recorded so far
  Phase phase = Phase::Moving;
  double tc = 0;                          ///< last TC read [counts]
  double elapsed_s = 0;                   ///< Clock time since run() started [s]
  std::optional<double> eta_s;            ///< estimated remaining Clock time [s]
  std::optional<double> corner_sigma_mm;  ///< largest predicted corner 1-sigma [mm]
  std::string label;                      ///< current target's label
  /// With a tracker: the tool's name in its stream and its message rate [Hz] (Tracker).
  std::string tracker_tool;
  double tracker_rate_hz = 0;
};
using ProgressFn = std::function<void(const Progress&)>;

class TargetSource;

/// The serial line time of one AE reading at `baud` [s]: 20 bytes (a "128,1234,64,250\r\n"
/// line and room) of 10 bits each (8N1).
constexpr double aeLineTimeS(double baud) { return 20.0 * 10.0 / baud; }
/// The default AE latency (CollectOptions::ae_latency_s) [s]: half of `frame_period_s` (the US
/// machine fires its lines one after another through a frame and the board reports once per
/// frame: the line that saw the AE fired anywhere in it, half a frame before the report on
/// average) plus `line_s` (the report's own serial line time; the stamp is taken when its last
/// byte arrives). docs/hardware.md "Search while moving on a UR" says how to measure it.
double defaultAeLatencyS(double line_s, double frame_period_s);

/// Options of a collection. Lengths [mm], times [s] unless named.
struct CollectOptions {
  /// "fast" (default) or "paper". Also selects the workflow details below through
  /// applyStrategyPreset(): the paper's fixed 5 mm adjust gap and raise-before-every-move, or
  /// the fast workflow's learned gap and in-plane moves without the raise.
  std::string strategy = "fast";
  SearchOptions search;
  /// Paper adjust gap: before each search the image is moved by (0, -gap, 0) [mm].
  double adjust_gap_mm = 5.0;
  /// Learn the gap: gap = clamp(sqrt(2) sigma + factor * largest of the last three misses,
  /// min, adjust_gap_mm), sigma the beam width fitted at a similar depth, a miss the distance
  /// between the predicted and the found mid-plane. If the AE is not found from a learned gap,
  /// the search is retried once from adjust_gap_mm. Off for "paper".
  bool adaptive_gap = true;
  double adaptive_gap_min_mm = 0.5;
  double adaptive_gap_factor = 2.0;
  /// Safe approach: raise by this much above the search start, then descend linearly [mm].
  double clearance_mm = 20.0;
  /// Skip the raise when the move does not change the probe's orientation (an in-plane
  /// translation keeps the AE in front of the probe face along the whole straight path).
  /// Only consulted when straight_when_clear is off.
  bool raise_only_when_rotating = true;
  /// fast: move straight to the search start (one move, no raise) when straightPathClearance()
  /// (safety.hpp) proves, with the current X and P estimates, that the AE stays at least
  /// approach_margin_mm in front of the probe face all along the moveL path and that the face
  /// goes at most approach_face_drop_mm deeper than the deeper of the path's end poses. Off for
  /// "paper".
  bool straight_when_clear = true;
  /// Covers the plan's error: before the online estimate the predicted mid-plane is off by up to
  /// ~3 mm (the learned gaps show it), after it by well under 1 mm [mm].
  double approach_margin_mm = 5.0;
  /// How much deeper than its end poses a straight path's probe face may go [mm]. The chord of
  /// a rotation about the AE passes nearer the AE than the arc (by R (1 - cos(a/2)), 4 mm for
  /// 30 deg at R = 120 mm), which dips the face by about as much; the AE clearance above bounds
  /// the dip towards the AE, this bounds it towards the tank floor: the end poses are where the
  /// protocol puts the probe anyway, so a floor at least this far below the probe's lowest
  /// protocol pose is never touched. Set 0 for a tank whose floor is that close.
  double approach_face_drop_mm = 5.0;
  /// fast: when the straight path is not clear, raise by the smallest of min_raise_mm,
  /// 2 min_raise_mm, ... (then clearance_mm) whose raised leg passes the same test; a shorter
  /// raise is a shorter descent (20 mm cost 0.5 s of motion at 50 mm/s). 0 (paper): always
  /// clearance_mm. [mm]
  double min_raise_mm = 5.0;
  /// fast: visit the protocol's targets in an order that shortens the approaches between them
  /// (docs/collect.md "Visit order"); off: protocol order. The journal keeps the protocol's
  /// indices. Off for "paper".
  bool reorder_targets = true;
  /// With reorder_targets: the next target is the first of the shortest tour in planned time
  /// over the targets left, from the last one recorded (VisitPlanner, collect/tour.hpp;
  /// re-planned before every target, so a resumed run, a skip or a pause plans from the
  /// journal's state). false: the nearest orientation next, greedy from the origin's (ties in
  /// protocol order), the order before issue 18.
  bool shortest_tour = true;
  /// The planned time of a move, for the visit order only (collect/tour.hpp): the rotation's
  /// acceleration (MoveLimits has none) [rad/s^2], and what every move costs besides its
  /// motion: the controller's program start and the settle before a reading at rest [s]. The
  /// simulator's figures (docs/simulator.md "Timing": 300 deg/s^2, 0.1 s, 0.3 s).
  double plan_angular_accel_rad_per_s2 = 5.235987755982989;
  double plan_program_start_s = 0.1;
  double plan_settle_s = 0.3;
  /// fast: when the search after an approach reads while the arm moves (a sweep: a robot with
  /// Robot::startMove and fast_sweep), each move of the approach is started and the engine
  /// waits until the arm has arrived, then begins the sweep: no settle time, which only a
  /// reading at rest needs. The same poses as stop and go, so the same clearance proof
  /// (docs/collect.md "Blended approach"). Off for "paper" and for robots without startMove.
  bool blend_approach = true;
  MoveLimits move;      ///< limits sent with every move
  SafetyLimits safety;  ///< checked before every move
  /// Online estimate from this many observations on; re-plans with it when usable.
  std::size_t online_min_observations = 5;
  bool online_estimate = true;
  /// AE frames read for the recorded reading when the search did not end with reads at the
  /// final pose; the median-DLY frame is recorded (a real reading, not an average).
  int record_reads = 1;
  /// A valid reading (ES in [1, ntotal], DLY >= 0) must arrive within this many attempts.
  int max_invalid_readings = 20;
  /// Reported poses averaged for a measurement (search positions, the recorded pose): the
  /// controller streams its pose (UR: 500 Hz), each with noise; the mean of n has 1/sqrt(n).
  int pose_samples = 8;
  /// Sweeps on a robot that keeps a time-stamped pose stream (Robot::poseAt; the UR adapter):
  /// each AE frame is paired with the pose at its stamp (AeReading::t_s, on receipt) less this
  /// latency, the time from the moment the frame saw the AE to its receipt [s]. nullopt:
  /// defaultAeLatencyS(ae_line_s, the frame period the collection's sweeps measure). A robot
  /// without a stamped stream (the simulator's) pairs each frame with the poses reported after
  /// it (docs/hardware.md "Search while moving on a UR").
  std::optional<double> ae_latency_s;
  /// The serial line time of one AE reading, for the default latency [s]: aeLineTimeS(115200),
  /// 1.74 ms. `aecal collect` sets it from --baud.
  double ae_line_s = aeLineTimeS(115200.0);
  /// With a tracker (Collector's `tracker`): how the marker's pose is recorded with each
  /// observation (docs/collect.md "Tracked marker").
  TrackerRecordOptions tracker;
  std::chrono::milliseconds move_timeout{60000};
  std::chrono::milliseconds read_timeout{2000};
  ProbeGeometry probe;  ///< for localisation (Eq. 1-2) and the image corners
  /// Chooses further targets once the protocol's own are recorded (the adaptive next-best-pose
  /// protocol); none: the protocol's list is the whole run. Each chosen target is journaled
  /// before it is collected, so a resumed run collects it rather than choosing again.
  std::shared_ptr<TargetSource> target_source;
  /// Who sets the AE board's sensitivity (docs/collect.md "AE sensitivity"). Off by default in
  /// the library (a program gets what it always got); `aecal collect` defaults to auto. The
  /// setting is recorded with every observation when the board reports one.
  AeSensitivityOptions ae_sensitivity;

  /// Set the workflow details to the strategy's preset ("paper": adjust_gap 5 mm fixed, raise
  /// by clearance_mm before every move, protocol order, one TC read per step; "fast": the
  /// defaults above). Throws
  /// InvalidArgument for another name.
  void applyStrategyPreset();
};

/// What a TargetSource sees when the engine asks it for the next target.
struct TargetContext {
  const std::vector<JournalObservation>& recorded;   ///< journal order, origin excluded
  const std::optional<CalibrationResult>& estimate;  ///< latest online estimate, if any
  const PlanningFrame& frame;                        ///< the X and P the plan uses now
  const CollectOptions& options;                     ///< limits, probe, clearance, gap
  const Eigen::Isometry3d& base_T_tool_now;          ///< last reported tooltip pose [mm]
  /// True if the moves to the target's search start (safe approach included) and the search's
  /// travel pass the safety checks (workspace, speeds, largest move). Nothing is sent.
  std::function<bool(const ProtocolTarget&)> feasible;
};

/// Chooses targets as a run goes (e.g. aecal::collect::AdaptiveSource, docs/collect.md).
class TargetSource {
 public:
  virtual ~TargetSource() = default;
  /// The next target, or std::nullopt to finish (stopReason() then says why).
  virtual std::optional<ProtocolTarget> next(const TargetContext& context) = 0;
  /// Most targets this source will ever add (for the progress line's n and ETA).
  virtual std::size_t budget() const = 0;
  /// Why next() returned std::nullopt ("largest corner sigma 0.28 mm <= 0.30 mm"), or empty.
  virtual std::string stopReason() const { return {}; }
};

/// The result of run().
struct CollectReport {
  Status status = Status::Completed;
  std::string message;     ///< what happened, with the device and the numbers
  std::string what_to_do;  ///< the user's next step
  std::size_t recorded = 0;
  std::size_t total = 0;
  std::optional<CalibrationResult> estimate;  ///< latest online estimate, if any
  std::string stop_reason;  ///< the target source's reason to finish, if it had one
  /// The protocol index of the target being collected when the run paused (none: the origin
  /// or between targets); `aecal collect --resume J --skip-target N` names it as N = index + 1.
  std::optional<std::size_t> paused_target;
  std::size_t skipped = 0;  ///< targets given up on ("skip" lines of the journal)
};

/// Initial X from the taught poses (docs/math.md "Motion planning"): initialEstimateFromTaught()
/// (core/motion.hpp) on `teach`'s O, Px, Py, offset and base up; the result's warnings name what
/// looks wrong (left-handed teach, z pointing up, Px/Py too close or parallel). Throws
/// InvalidArgument if Px - O or Py - O is shorter than 1 mm or they are parallel.
TaughtFrame estimateFromTeach(const Teach& teach);
/// The taught estimate was a copy of TaughtFrame (same X, z_points_down and warnings); one
/// concept now. Kept for one release (CHANGELOG.md).
using TeachEstimate [[deprecated("use aecal::TaughtFrame")]] = TaughtFrame;

/// The engine. Not copyable; one per run (or per resumed run).
class Collector {
 public:
  /// A new run: `journal` was just created with the same protocol, teach and probe. With a
  /// `tracker` (it must outlive the Collector), every observation is recorded at rest with the
  /// marker's pose (Observation::tracker_T_marker; docs/collect.md "Tracked marker").
  Collector(Robot& robot, AeSensor& ae, Clock& clock, Protocol protocol, Teach teach,
            CollectOptions options, JournalWriter& journal, Tracker* tracker = nullptr);
  /// A resumed run: continues after what `contents` (read from the journal) holds.
  Collector(Robot& robot, AeSensor& ae, Clock& clock, const JournalContents& contents,
            CollectOptions options, JournalWriter& journal, Tracker* tracker = nullptr);
  ~Collector();
  Collector(const Collector&) = delete;
  Collector& operator=(const Collector&) = delete;

  /// Runs until every target is recorded or something needs the user. Polls `stop_flag`
  /// (e.g. set by a SIGINT handler) between steps: then stops the robot, journals the pause
  /// and returns Interrupted. May be called again after a pause to continue.
  CollectReport run(const std::atomic<bool>* stop_flag = nullptr, const ProgressFn& progress = {});

  /// Observations recorded so far (resumed ones first), in journal order.
  std::vector<Observation> observations() const;
  /// Per-observation costs, same order as observations().
  std::vector<SearchCost> costs() const;
  /// The X the planner uses now (taught estimate until the online estimate takes over).
  Eigen::Isometry3d planningToolTImage() const;
  /// The taught estimate and its warnings.
  const TaughtFrame& teachEstimate() const;
  /// The latest online estimate, if any.
  std::optional<CalibrationResult> onlineEstimate() const;
  /// The robot as guarded by the safety limits (moves refused so far, ...).
  const GuardedRobot& guardedRobot() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Online / final estimate from observations: closed form, then (when aecal::solve is built)
/// the default `auto` pipeline (RANSAC when outliers are suspected, Ceres with covariance and
/// predicted corner sigmas). std::nullopt when the data cannot determine X yet.
std::optional<CalibrationResult> estimateCalibration(const std::vector<Observation>& observations,
                                                     const ProbeGeometry& probe);

/// The final solve of a collection's data set: the default pipeline (`calibrate`, closed form
/// -> RANSAC when needed -> Ceres with covariance) with the quality gate's bounds `gate` when
/// aecal::solve is built, else the closed form; `gate` is kept in the result either way. The
/// one place a collection chooses its solver (Session, `aecal collect`).
CalibrationResult solveCollected(const Dataset& dataset, const GateCriteria& gate);

/// The final solve in the tracked marker's frame, the deliverable of a collection with a
/// tracker (docs/collect.md "Tracked marker"): X = marker_T_image and P in the tracker's frame
/// from the same observations, with the tracker's noise in the stated sigmas (aecal solve's
/// `--pose tracker`, solveDataset, when aecal::solve is built; else the closed form), and its
/// own covariance and gate (`gate`). std::nullopt unless every observation has a tracker pose.
std::optional<CalibrationResult> solveCollectedInMarkerFrame(const Dataset& dataset,
                                                             const GateCriteria& gate);

}  // namespace aecal::collect
