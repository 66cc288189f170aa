#pragma once
/// \file
/// A quick recheck of an existing calibration, and its update (docs/collect.md "Rechecking a
/// calibration"; the paper: "this procedure can be repeated regularly as a quick automatic
/// improvement/update of the previously computed transformation matrix").
///
/// A check visits a few poses with the stored X (a normal collection: Session, journal,
/// resume), predicts where the AE must appear in each image from the stored X and P, and tests
/// the measured image points against that prediction:
///
///     r = (X^-1 B_i^-1 P - s o p_i)_i,   C = D + G Sigma G^T,   T = b^T M^-1 b,
///     b = G_X^T C^-1 r,   M = G_X^T C^-1 G_X
///
/// with D the image noise of a new observation, G the prediction's Jacobian in (X, P), G_X its
/// X columns and Sigma the stored covariance: T is the remount's score statistic. T / 6 is
/// F(6, dof) distributed when nothing changed (dof: the degrees of freedom of the stored noise
/// estimate), so the false-alarm rate is `alpha`. "Cannot tell" when the test did not reject
/// but its power against a remount that moves the image corners by 1 mm at these poses is below
/// `power`. A drifted calibration is updated by MAP: the check's observations with the stored
/// (X, P) as a Gaussian prior whose X part is widened by a remount's size; unless a remount
/// does not explain the change (the AE moved), when no update is made.
///
///     CheckPrior prior = checkPrior(parent_result, &parent_dataset);
///     CheckPlan plan = planCheck(prior, teach, {});   // protocol, poses, predicted power
///     Session s = Session::start(journal, devices, plan.protocol, plan.teach,
///                                checkCollectOptions(opt), context);
///     CheckRun run = runCheck(s, prior, {}, gate);     // run.outcome: verdict, update

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/session.hpp"
#include "aecal/core/dataset.hpp"
#include "aecal/core/directivity.hpp"
#include "aecal/core/gate.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/core/result.hpp"
#include "aecal/core/teach.hpp"

namespace aecal::collect {

/// A check's journal is a collection journal (strategy "fast", protocol "check") whose header
/// carries context.check (docs/formats.md "A check's result and journal"); its "format" is this.
inline constexpr const char* kCheckContextFormat = "aecal-check";

/// What a check knows of the calibration it tests.
struct CheckPrior {
  Eigen::Isometry3d tool_T_image = Eigen::Isometry3d::Identity();  ///< stored X
  Eigen::Vector3d P_base = Eigen::Vector3d::Zero();                ///< stored P [mm]
  Eigen::Vector2d scale = Eigen::Vector2d::Ones();                 ///< stored scale of p
  /// Covariance of (rho [mm], omega [rad], P [mm]) (9x9), right perturbation as result.hpp.
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  /// True: the joint covariance, X-P cross terms included, from the parent's data set; false:
  /// the stored covariance_X and covariance_P as independent blocks (no data set at hand).
  bool joint = false;
  /// Image noise of one observation (lateral, elevational, axial) [mm]: the parent's noise
  /// model (the sigmas its covariance assumes).
  Eigen::Vector3d sigma_mm = Eigen::Vector3d(0.1, 0.3, 0.05);
  /// Degrees of freedom of that noise estimate (Satterthwaite's pool of the per-axis dof;
  /// kKnownNoiseDof when the sigmas were stated, not estimated).
  double noise_dof = 0;
  NoiseModelReport noise_model;  ///< the parent's, carried into an update
  /// The probe whose image corners measure a remount (the parent data set's, else the default).
  ProbeGeometry probe;
  /// The AE directivity the stored result corrected its data for (CalibrationResult::
  /// directivity): the check's own observations are corrected with it, so that they are
  /// compared with X as its data were. Absent: they are compared as recorded.
  std::optional<DirectivityModel> directivity;
};

/// The dof used for stated (known) sigmas: F(k, 1000) is within 1 % of chi-square(k) / k at the
/// quantiles a check uses.
inline constexpr double kKnownNoiseDof = 1000.0;

/// The prior from a stored result. With `parent` (the data set the result was solved from) the
/// covariance is the joint (J^T W J)^-1 at the stored X, P over its inliers with the noise
/// model's sigmas, and the probe is its; without it the stored blocks and `probe`. Throws InvalidArgument when the result has no
/// covariance or is not observable (nothing to check against).
CheckPrior checkPrior(const CalibrationResult& result, const Dataset* parent = nullptr,
                      const ProbeGeometry& probe = {});

/// The check's test and decision rules.
struct CheckOptions {
  double alpha = 0.01;         ///< false-alarm rate of "drifted" on an unchanged probe
  double power = 0.9;          ///< "still valid" needs this power against the remount below
  /// The remount to detect: any rigid change of X that moves the four image corners by this
  /// much, root mean square [mm]. A 1 mm translation is 1 mm; 1 mm plus 1 deg is 1-1.3 mm.
  double detect_mm = 1.0;
  /// The update's prior on how far a remount moves X (1-sigma per axis), added to the stored
  /// covariance of X: large against the stored sigma, so the check's data decide.
  double remount_sigma_mm = 3.0;
  double remount_sigma_deg = 3.0;
  /// Default pose count: at least ... (6: with fewer, one search's error, whose tail is heavier
  /// than the Gaussian noise model's, weighs too much: false alarms 6/200 at 3-4 poses against
  /// 3/200 at 6 on the simulator, docs/benchmarks.md "Recheck of a calibration")
  std::size_t min_poses = 6;
  std::size_t max_poses = 14;  ///< ... and at most (the quick protocol's: a recalibration)
  /// True when every field is in range; otherwise `why` names it.
  bool isValid(std::string* why = nullptr) const;
};

/// The check's poses: rotations of +-20 deg about the image axes at AE positions spread over
/// the image, ordered so every prefix turns about as many axes as it can. At most
/// CheckOptions::max_poses (14) targets; `n` of them.
Protocol checkProtocol(std::size_t n);

/// The test on a set of observations.
struct CheckTest {
  std::size_t observations = 0;
  /// The remount test's T = b^T M^-1 b (check.cpp; docs/collect.md): chi-square(k) x the noise
  /// estimate's F factor when nothing moved.
  double statistic = 0;
  std::size_t k = 0;          ///< rank of M: 6 when the poses see every remount direction
  double omnibus = 0;         ///< r^T C^-1 r over all 3 x observations
  /// What a remount does not explain, omnibus - statistic: F(rest_k, dof) x rest_k when the
  /// only change is a remount (or none). Large: the AE or the tank moved, or more than X changed.
  double rest_statistic = 0;
  /// The rest by image axis (lateral, elevational, axial): e_a^T (C^-1 e)_a summed over the
  /// poses, e the residual once the fitted remount is taken out. The three add up to
  /// rest_statistic (one can be slightly negative through C's correlations); which axis
  /// carries it says where to look (docs/collect.md "Rechecking a calibration"). Zero unless
  /// the poses determine all six remount components.
  Eigen::Vector3d rest_by_axis = Eigen::Vector3d::Zero();
  std::size_t rest_k = 0;     ///< 3 x observations - k
  double rest_p_value = 1;
  double dof = 0;             ///< of the noise estimate (the F test's denominator)
  double threshold = 0;       ///< T above this rejects at alpha
  double p_value = 1;         ///< P(F(k, dof) >= T / k)
  /// Against the least detectable remount that moves the image corners by detect_mm RMS.
  double power = 0;
  double noncentrality = 0;   ///< of that remount
  /// Generalised least-squares estimate of the remount X_old^-1 X_new (rho [mm], omega [rad])
  /// and its 1-sigma, when the observations determine all six components.
  std::optional<Eigen::Matrix<double, 6, 1>> remount;
  std::optional<Eigen::Matrix<double, 6, 1>> remount_sigma;
  std::vector<double> residual_mm;  ///< |prediction - measurement| per observation [mm]
};

/// T, its p-value and the power, for `observations` (image points in the data's unit times the
/// prior's scale, i.e. mm).
CheckTest testObservations(const std::vector<Observation>& observations, const CheckPrior& prior,
                           const CheckOptions& options);

/// F(k, dof) survival P(F >= f), and its noncentral version (noncentrality lambda).
double fSurvival(double f, double k, double dof);
double noncentralFSurvival(double f, double k, double dof, double lambda);
/// The f with fSurvival(f, k, dof) = alpha.
double fQuantileUpper(double alpha, double k, double dof);

/// What a check will do before it moves.
struct CheckPlan {
  /// A teach whose initial X is the stored X exactly (O from `teach`, Px and Py along the stored
  /// image axes, the offset its translation): the engine plans with the calibration under test.
  Teach teach;
  Protocol protocol;        ///< checkProtocol(poses)
  std::size_t poses = 0;    ///< targets (the origin alignment is one more observation)
  double predicted_power = 0;  ///< of the test at the planned poses
  bool power_reached = false;  ///< predicted_power >= options.power (else poses = max_poses)
  std::string reason;          ///< one sentence: why this many poses
};

/// The plan: `poses` targets if given, else the fewest in [min_poses, max_poses] whose
/// predicted power (poses from the planner with the stored X and P, origin from `teach`'s O)
/// reaches options.power.
CheckPlan planCheck(const CheckPrior& prior, const Teach& teach, const CheckOptions& options,
                    std::optional<std::size_t> poses = std::nullopt);

/// The collection options of a check: `options` with the online estimate off, so every pose is
/// planned with the stored X (the calibration under test, not a re-estimate from a few poses).
CollectOptions checkCollectOptions(CollectOptions options);

enum class CheckVerdict { StillValid, Drifted, CannotTell };
/// "still valid", "drifted: the probe was remounted or bent", "cannot tell: too few or too weak poses"
const char* toString(CheckVerdict v);

struct CheckOutcome {
  CheckVerdict verdict = CheckVerdict::CannotTell;
  CheckTest test;
  std::string message;  ///< the verdict with its numbers and what to do
  /// When drifted: the MAP update (its gate bounds `gate`; noise model the parent's). None when
  /// a remount does not explain the change (CheckTest::rest_p_value < alpha: the AE or the tank
  /// moved, or more than X changed), since an update would put that change into X.
  std::optional<CalibrationResult> updated;
};

/// The check's observations (origin alignment first, then the targets) judged against `prior`;
/// when drifted, updated (updateCalibration) and gated by `gate`.
CheckOutcome evaluateCheck(const std::vector<Observation>& observations, const CheckPrior& prior,
                           const CheckOptions& options, const GateCriteria& gate);

/// The MAP update of X and P from `observations` with the prior N((X, P), covariance +
/// remount) (docs/collect.md "Rechecking a calibration"): Gauss-Newton, posterior covariance
/// the inverse of the posterior information. Summary solver "check-map".
CalibrationResult updateCalibration(const std::vector<Observation>& observations,
                                    const CheckPrior& prior, const CheckOptions& options,
                                    const GateCriteria& gate);

/// A check run on a Session (started with plan.protocol, plan.teach and checkCollectOptions(),
/// or resumed on a check's journal).
struct CheckRun {
  SessionResult session;                  ///< the collection (report, data set, statistics)
  std::vector<Observation> observations;  ///< the origin alignment, then the targets
  std::optional<CheckOutcome> outcome;    ///< when the session completed
};
/// Runs the session to its end, then judges what it recorded (the origin alignment read back
/// from the journal, the targets from the session's memory).
CheckRun runCheck(Session& session, const CheckPrior& prior, const CheckOptions& options, const GateCriteria& gate,
                  const std::atomic<bool>* stop_flag = nullptr, const ProgressFn& progress = {});

}  // namespace aecal::collect
