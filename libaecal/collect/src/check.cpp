// A recheck of a stored calibration and its update (collect/check.hpp; the derivations are in
// docs/collect.md "Rechecking a calibration").
#include "aecal/collect/check.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <fmt/core.h>

#include "aecal/collect/planner.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/ransac.hpp"  // detail::incompleteBeta
#include "aecal/core/se3.hpp"
#include "aecal/core/uncertainty.hpp"

namespace aecal::collect {

namespace {

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat39 = Eigen::Matrix<double, 3, 9>;
constexpr double kPi = 3.14159265358979323846;
double degToRad(double d) { return d * kPi / 180.0; }

/// The AE where X and P put it in image i, and the Jacobian of that point in (rho, omega, P)
/// (right perturbation X exp(xi^)): d/drho = -I, d/domega = [y]x, d/dP = R_X^T R_B^T.
Eigen::Vector3d predict(const Eigen::Isometry3d& B, const Eigen::Isometry3d& X,
                        const Eigen::Vector3d& P, Mat39* G) {
  const Eigen::Vector3d y = X.inverse() * (B.inverse() * P);
  if (G) {
    G->block<3, 3>(0, 0) = -Eigen::Matrix3d::Identity();
    G->block<3, 3>(0, 3) = aecal::hat(y);
    G->block<3, 3>(0, 6) = X.linear().transpose() * B.linear().transpose();
  }
  return y;
}

Eigen::Vector3d scaledPoint(const Observation& o, const Eigen::Vector2d& s) {
  return {s(0) * o.p_image.x(), o.p_image.y(), s(1) * o.p_image.z()};
}

/// Stacked prediction residuals r, Jacobian G and noise D of `obs` at (X, P).
struct Stack {
  Eigen::VectorXd r;
  Eigen::MatrixXd G;
  Eigen::VectorXd d;  ///< diagonal of D (variances)
};
Stack stack(const std::vector<Observation>& obs, const Eigen::Isometry3d& X,
            const Eigen::Vector3d& P, const CheckPrior& prior) {
  const Eigen::Index n = static_cast<Eigen::Index>(obs.size());
  Stack s{Eigen::VectorXd(3 * n), Eigen::MatrixXd(3 * n, 9), Eigen::VectorXd(3 * n)};
  for (Eigen::Index i = 0; i < n; ++i) {
    Mat39 G;
    const Observation& o = obs[static_cast<std::size_t>(i)];
    s.r.segment<3>(3 * i) = predict(o.base_T_tool, X, P, &G) - scaledPoint(o, prior.scale);
    s.G.block<3, 9>(3 * i, 0) = G;
    s.d.segment<3>(3 * i) = prior.sigma_mm.cwiseAbs2();
  }
  return s;
}

/// The observations as the calibration's own data were solved: each AE moved off the image
/// plane by the directivity shift the stored result corrected for (docs/solvers.md
/// "Directivity correction"), else as recorded.
std::vector<Observation> asCalibrated(const std::vector<Observation>& obs,
                                      const CheckPrior& prior) {
  if (!prior.directivity) return obs;
  return withDirectivityCorrection(
      obs, directivityShifts(*prior.directivity, obs, prior.tool_T_image.linear()));
}

double poissonLogPmf(double j, double mu) { return j * std::log(mu) - mu - std::lgamma(j + 1); }

}  // namespace

bool CheckOptions::isValid(std::string* why) const {
  const auto bad = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (!(alpha > 0 && alpha < 0.5)) return bad(fmt::format("alpha = {} must be in (0, 0.5)", alpha));
  if (!(power > 0 && power < 1)) return bad(fmt::format("power = {} must be in (0, 1)", power));
  if (!(detect_mm > 0) || !std::isfinite(detect_mm))
    return bad("the remount to detect must be > 0 mm");
  if (!(remount_sigma_mm > 0) || !(remount_sigma_deg > 0) || !std::isfinite(remount_sigma_mm) ||
      !std::isfinite(remount_sigma_deg))
    return bad("the remount prior must be > 0 mm and > 0 deg");
  if (min_poses < 1 || min_poses > max_poses || max_poses > checkProtocol(100).targets.size())
    return bad(fmt::format("poses must satisfy 1 <= min ({}) <= max ({}) <= {}", min_poses,
                           max_poses, checkProtocol(100).targets.size()));
  return true;
}

CheckPrior checkPrior(const CalibrationResult& result, const Dataset* parent,
                      const ProbeGeometry& probe) {
  if (!result.observability.observable || !result.covariance_X || !result.covariance_P)
    throw InvalidArgument(
        "the calibration has no covariance of X and P (unobservable data, or a solver that "
        "does not compute one): a check needs it to know what to expect; solve the data set "
        "again with the default solver ('aecal solve DATA -o result.json')");
  CheckPrior p;
  p.tool_T_image = result.tool_T_image;
  p.P_base = result.P_base;
  p.scale = result.scale;
  p.probe = parent ? parent->probe : probe;
  p.directivity = result.directivity;
  if (result.noise_model) {
    p.noise_model = *result.noise_model;
    if ((result.noise_model->used_mm.array() > 0).all()) p.sigma_mm = result.noise_model->used_mm;
    // Satterthwaite: the three per-axis variance estimates are independent, each with its dof
    // r_a, and share the statistic about equally, so their pooled factor has 9 / sum(1 / r_a).
    const Eigen::Vector3d r = result.noise_model->dof.cwiseMax(1.0);
    p.noise_dof = result.noise_model->model == "estimated"
                      ? std::min(kKnownNoiseDof, 9.0 / r.cwiseInverse().sum())
                      : kKnownNoiseDof;
  } else {
    p.noise_dof = kKnownNoiseDof;
    p.noise_model.stated_mm = p.noise_model.used_mm = p.noise_model.weights_mm = p.sigma_mm;
    p.noise_model.reason = "no noise model stored: the default sigmas";
  }
  p.covariance.setZero();
  p.covariance.block<6, 6>(0, 0) = *result.covariance_X;
  p.covariance.block<3, 3>(6, 6) = *result.covariance_P;
  if (parent && !parent->observations.empty()) {
    // The joint information of the stored fit over its inliers, with the sigmas the stored
    // covariance assumes: its inverse carries the X-P correlation the result file does not.
    std::vector<bool> rejected(parent->observations.size(), false);
    for (std::size_t i : result.rejected)
      if (i < rejected.size()) rejected[i] = true;
    Mat9 H = Mat9::Zero();
    const Eigen::Vector3d w = p.sigma_mm.cwiseInverse().cwiseAbs2();
    std::size_t used = 0;
    for (std::size_t i = 0; i < parent->observations.size(); ++i) {
      if (rejected[i]) continue;
      Mat39 G;
      (void)predict(parent->observations[i].base_T_tool, p.tool_T_image, p.P_base, &G);
      H.noalias() += G.transpose() * w.asDiagonal() * G;
      ++used;
    }
    Eigen::SelfAdjointEigenSolver<Mat9> es(H);
    if (used >= 4 && es.eigenvalues().minCoeff() > 1e-12 * es.eigenvalues().maxCoeff()) {
      p.covariance = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() *
                     es.eigenvectors().transpose();
      p.joint = true;
      // That information is the random part only. The stored covariance can hold more: the
      // mid-plane systematic of a searched collection (docs/solvers.md "Mid-plane
      // systematic"). Its excess over the joint blocks (the positive part) is added to them,
      // so the prior is never tighter than the stored result; a sum of positive semidefinite
      // terms, it keeps the matrix a covariance.
      auto addExcess = [&](int at, int size, const Eigen::MatrixXd& stored) {
        const Eigen::MatrixXd d = stored - p.covariance.block(at, at, size, size);
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ed(0.5 * (d + d.transpose()));
        p.covariance.block(at, at, size, size) +=
            ed.eigenvectors() * ed.eigenvalues().cwiseMax(0.0).asDiagonal() *
            ed.eigenvectors().transpose();
      };
      addExcess(0, 6, *result.covariance_X);
      addExcess(6, 3, *result.covariance_P);
    }
  }
  return p;
}

Protocol checkProtocol(std::size_t n) {
  // (axis, sign, x, z): each axis turned once before any twice, the AE spread over the image
  // (x in +-10 mm, z in 16-32 mm) so the lever arms of a rotation differ from pose to pose.
  struct Row {
    int axis;  // -1: no rotation
    double deg, x, z;
  };
  static const Row rows[] = {{0, 20, -10, 18}, {1, 20, 10, 30},  {2, 20, -8, 28},
                             {0, -20, 10, 24}, {1, -20, -10, 22}, {2, -20, 8, 16},
                             {-1, 0, 0, 25},   {0, 20, 8, 32},    {1, 20, -8, 16},
                             {2, 20, 10, 20},  {0, -20, -8, 28},  {1, -20, 8, 20},
                             {2, -20, -10, 32}, {-1, 0, 12, 18}};
  Protocol p;
  p.name = "check";
  p.description = "aecal check: +-20 deg about the image axes, AE spread over the image";
  const std::size_t m = std::min(n, std::size(rows));
  for (std::size_t i = 0; i < m; ++i) {
    ProtocolTarget t;
    const Row& r = rows[i];
    if (r.axis >= 0) t.rotation_rad[r.axis] = degToRad(r.deg);
    t.ae_xz_mm = Eigen::Vector2d(r.x, r.z);
    t.label = (r.axis < 0 ? std::string("rot_0") : fmt::format("rot_{}{:+g}", "xyz"[r.axis], r.deg)) +
              "_c" + std::to_string(i + 1);
    p.targets.push_back(t);
  }
  return p;
}

double fSurvival(double f, double k, double dof) {
  if (!(f > 0)) return 1.0;
  return aecal::detail::incompleteBeta(0.5 * dof, 0.5 * k, dof / (dof + k * f));
}

double noncentralFSurvival(double f, double k, double dof, double lambda) {
  if (!(lambda > 0)) return fSurvival(f, k, dof);
  // Poisson(lambda / 2) mixture of central F's: chi2(k, lambda) = sum_j w_j chi2(k + 2j).
  const double mu = 0.5 * lambda;
  const double jmax = mu + 12.0 * std::sqrt(mu) + 30.0;
  double sum = 0, weight = 0;
  for (double j = std::max(0.0, std::floor(mu - 12.0 * std::sqrt(mu))); j <= jmax; ++j) {
    const double w = std::exp(poissonLogPmf(j, mu));
    weight += w;
    sum += w * fSurvival(f * k / (k + 2 * j), k + 2 * j, dof);
  }
  return std::min(1.0, sum / std::max(weight, 1e-300));
}

double fQuantileUpper(double alpha, double k, double dof) {
  double lo = 0, hi = 1;
  while (fSurvival(hi, k, dof) > alpha && hi < 1e9) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (fSurvival(mid, k, dof) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

CheckTest testObservations(const std::vector<Observation>& observations, const CheckPrior& prior,
                           const CheckOptions& options) {
  const std::vector<Observation> obs = asCalibrated(observations, prior);
  CheckTest t;
  t.observations = obs.size();
  t.dof = prior.noise_dof;
  if (obs.empty()) return t;
  const Stack s = stack(obs, prior.tool_T_image, prior.P_base, prior);
  // C = D + G Sigma G^T: the new observation's noise plus what the stored estimate's own
  // uncertainty moves the prediction by (correlated across poses).
  Eigen::MatrixXd C = s.G * prior.covariance * s.G.transpose();
  C.diagonal() += s.d;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(C);
  t.omnibus = s.r.dot(ldlt.solve(s.r));
  // The remount test: a remount xi moves every prediction by G_X xi, so the residuals' part in
  // the span of G_X (C-metric) carries all of a remount's signal with 6 dof instead of 3N:
  // T = b^T M^-1 b, b = G_X^T C^-1 r, M = G_X^T C^-1 G_X; chi-square(k = rank M) when nothing
  // moved (docs/collect.md "Rechecking a calibration").
  const Eigen::MatrixXd GX = s.G.leftCols<6>();
  const Eigen::Matrix<double, 6, 6> M = GX.transpose() * ldlt.solve(GX);
  const Eigen::Matrix<double, 6, 1> b = GX.transpose() * ldlt.solve(-s.r);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(M);
  const double emax = std::max(es.eigenvalues().maxCoeff(), 1e-300);
  Eigen::Matrix<double, 6, 6> Mpinv = Eigen::Matrix<double, 6, 6>::Zero();
  for (int i = 0; i < 6; ++i) {
    const double e = es.eigenvalues()(i);
    if (e <= 1e-9 * emax) continue;
    ++t.k;
    Mpinv += es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose() / e;
  }
  t.statistic = b.dot(Mpinv * b);
  t.rest_k = 3 * obs.size() - t.k;
  t.rest_statistic = std::max(0.0, t.omnibus - t.statistic);
  if (t.rest_k > 0) {
    const double kr = static_cast<double>(t.rest_k);
    t.rest_p_value = fSurvival(t.rest_statistic / kr, kr, t.dof);
  }
  const double k = static_cast<double>(std::max<std::size_t>(t.k, 1));
  t.p_value = fSurvival(t.statistic / k, k, t.dof);
  const double fcrit = fQuantileUpper(options.alpha, k, t.dof);
  t.threshold = fcrit * k;
  // Power against the least detectable remount of the stated size: noncentrality xi^T M xi;
  // it moves the image corners by xi^T K xi (mean square), K = 1/4 sum_c J_c^T J_c,
  // J_c = [I, -[c]x]. The least noncentrality over xi^T K xi = d^2 is d^2 times the smallest
  // generalised eigenvalue of (M, K).
  Eigen::Matrix<double, 6, 6> K = Eigen::Matrix<double, 6, 6>::Zero();
  for (const Eigen::Vector3d& c : prior.probe.corners()) {
    Eigen::Matrix<double, 3, 6> Jc;
    Jc << Eigen::Matrix3d::Identity(), -aecal::hat(c);
    K += 0.25 * Jc.transpose() * Jc;
  }
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> ges(M, K);
  t.noncentrality =
      std::max(0.0, ges.eigenvalues().minCoeff()) * options.detect_mm * options.detect_mm;
  t.power = t.k == 6 ? noncentralFSurvival(fcrit, k, t.dof, t.noncentrality) : 0.0;
  if (t.k == 6) {
    // The generalised least-squares remount (r = predicted - measured, hence -r above).
    t.remount = Mpinv * b;
    t.remount_sigma = Mpinv.diagonal().cwiseSqrt();
    // e^T C^-1 e = omnibus - statistic for e = r + G_X remount, split by axis.
    const Eigen::VectorXd e = s.r + GX * *t.remount;
    const Eigen::VectorXd Ce = ldlt.solve(e);
    for (Eigen::Index i = 0; i < e.size(); ++i) t.rest_by_axis[i % 3] += e(i) * Ce(i);
  }
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(obs.size()); ++i)
    t.residual_mm.push_back(s.r.segment<3>(3 * i).norm());
  return t;
}

namespace {
/// Where the engine will record the origin and each target, planned with the stored X and P
/// (the origin: O moved along image y until the AE is in the plane).
std::vector<Observation> predictedObservations(const CheckPrior& prior, const Teach& teach,
                                               const Protocol& protocol) {
  const Eigen::Isometry3d& X = prior.tool_T_image;
  const Eigen::Vector3d y0 = X.inverse() * (teach.base_T_tool_O.inverse() * prior.P_base);
  PlanningFrame frame;
  frame.tool_T_image = X;
  frame.P_base = prior.P_base;
  frame.base_T_tool_origin = teach.base_T_tool_O * X *
                             Eigen::Translation3d(0.0, y0.y(), 0.0) * X.inverse();
  std::vector<Observation> out;
  Observation o;
  o.base_T_tool = frame.base_T_tool_origin;
  o.p_image = Eigen::Vector3d(y0.x() / prior.scale(0), 0.0, y0.z() / prior.scale(1));
  out.push_back(o);
  for (const ProtocolTarget& t : protocol.targets) {
    o.base_T_tool = planTargetPose(frame, t);
    o.p_image = Eigen::Vector3d(t.ae_xz_mm.x() / prior.scale(0), 0.0, t.ae_xz_mm.y() / prior.scale(1));
    out.push_back(o);
  }
  return out;
}
}  // namespace

CheckPlan planCheck(const CheckPrior& prior, const Teach& teach, const CheckOptions& options,
                    std::optional<std::size_t> poses) {
  std::string why;
  if (!options.isValid(&why)) throw InvalidArgument("check options: " + why);
  CheckPlan plan;
  // The teach whose estimateFromTeach() is the stored X: x and y of the image in the base at O.
  const Eigen::Isometry3d& X = prior.tool_T_image;
  const Eigen::Matrix3d base_R_image = teach.base_T_tool_O.linear() * X.linear();
  plan.teach = teach;
  plan.teach.base_t_Px = teach.base_T_tool_O.translation() + 30.0 * base_R_image.col(0);
  plan.teach.base_t_Py = teach.base_T_tool_O.translation() + 30.0 * base_R_image.col(1);
  plan.teach.tool_t_image_offset = X.translation();
  const auto powerAt = [&](std::size_t n) {
    return testObservations(predictedObservations(prior, teach, checkProtocol(n)), prior, options)
        .power;
  };
  if (poses) {
    if (*poses < 1 || *poses > checkProtocol(100).targets.size())
      throw InvalidArgument(fmt::format("--poses {}: a check visits 1 to {} poses", *poses,
                                        checkProtocol(100).targets.size()));
    plan.poses = *poses;
    plan.predicted_power = powerAt(*poses);
    plan.power_reached = plan.predicted_power >= options.power;
    plan.reason = fmt::format("{} poses as asked; predicted power {:.2f} against a remount that "
                              "moves the image corners by {:g} mm, at alpha {:g}",
                              *poses, plan.predicted_power, options.detect_mm, options.alpha);
    plan.protocol = checkProtocol(plan.poses);
    return plan;
  }
  for (std::size_t n = options.min_poses; n <= options.max_poses; ++n) {
    plan.poses = n;
    plan.predicted_power = powerAt(n);
    if (plan.predicted_power >= options.power) {
      plan.power_reached = true;
      break;
    }
  }
  plan.reason =
      plan.power_reached && plan.poses == options.min_poses
          ? fmt::format("{} poses, the fewest a check visits (one search's error weighs too much in "
                        "fewer); predicted power against a remount that moves the image corners "
                        "by {:g} mm {:.3f} at alpha {:g}, from the stored covariance",
                        plan.poses, options.detect_mm, plan.predicted_power, options.alpha)
      : plan.power_reached
          ? fmt::format("{} poses: the fewest whose predicted power against a remount that moves "
                        "the image corners by {:g} mm reaches {:g} at alpha {:g} ({:.3f}), from "
                        "the stored covariance",
                        plan.poses, options.detect_mm, options.power, options.alpha,
                        plan.predicted_power)
          : fmt::format("{} poses, the most a check visits, and still the predicted power against "
                        "a remount that moves the image corners by {:g} mm is only {:.2f} (wanted "
                        "{:g}): the stored calibration is too uncertain to tell such a remount "
                        "from its own error; a new collection ('aecal collect') is the better check",
                        plan.poses, options.detect_mm, plan.predicted_power, options.power);
  plan.protocol = checkProtocol(plan.poses);
  return plan;
}

CollectOptions checkCollectOptions(CollectOptions options) {
  options.online_estimate = false;
  return options;
}

const char* toString(CheckVerdict v) {
  switch (v) {
    case CheckVerdict::StillValid: return "still valid";
    case CheckVerdict::Drifted: return "drifted: the probe was remounted or bent";
    case CheckVerdict::CannotTell: return "cannot tell: too few or too weak poses";
  }
  return "?";
}

CalibrationResult updateCalibration(const std::vector<Observation>& observations,
                                    const CheckPrior& prior, const CheckOptions& options,
                                    const GateCriteria& gate) {
  const std::vector<Observation> obs = asCalibrated(observations, prior);
  // Prior: (xi, P) ~ N((0, P_old), Sigma + blockdiag(Q, 0)), xi the remount X_old^-1 X_new.
  Mat9 S = prior.covariance;
  for (int a = 0; a < 3; ++a) {
    S(a, a) += options.remount_sigma_mm * options.remount_sigma_mm;
    S(3 + a, 3 + a) += std::pow(degToRad(options.remount_sigma_deg), 2);
  }
  const Mat9 Sinv = S.ldlt().solve(Mat9::Identity());
  Vec9 theta = Vec9::Zero();  // (xi, P - P_old)
  Mat9 A = Mat9::Zero();
  int it = 0;
  bool converged = false;
  for (; it < 30; ++it) {
    const Eigen::Isometry3d X = prior.tool_T_image * se3::exp(theta.head<6>());
    const Eigen::Vector3d P = prior.P_base + theta.tail<3>();
    const Stack s = stack(obs, X, P, prior);
    const Eigen::VectorXd w = s.d.cwiseInverse();
    // The data's Jacobian is in the right tangent at X; the prior's coordinate xi composes with
    // it as exp(xi) exp(d) ~ exp(xi + d) for the few-mm / few-deg steps of a remount.
    A = s.G.transpose() * w.asDiagonal() * s.G + Sinv;
    const Vec9 g = s.G.transpose() * w.asDiagonal() * s.r + Sinv * theta;
    const Vec9 step = -A.ldlt().solve(g);
    theta += step;
    if (step.head<3>().norm() < 1e-9 && step.segment<3>(3).norm() < 1e-12 &&
        step.tail<3>().norm() < 1e-9) {
      converged = true;
      ++it;
      break;
    }
  }
  const Mat9 post = A.ldlt().solve(Mat9::Identity());
  CalibrationResult r;
  r.tool_T_image = prior.tool_T_image * se3::exp(theta.head<6>());
  r.P_base = prior.P_base + theta.tail<3>();
  r.scale = prior.scale;
  r.scale_estimated = false;
  r.covariance_X = post.topLeftCorner<6, 6>();
  r.covariance_P = post.bottomRightCorner<3, 3>();
  r.corner_sigma_mm = cornerSigmaMm(r.tool_T_image, *r.covariance_X, prior.probe);
  r.observability.observable = true;
  r.observability.verdict = "observable";
  r.observability.message = fmt::format(
      "observable with the parent calibration as the prior: {} check observations", obs.size());
  r.summary.solver = "check-map";
  r.summary.converged = converged;
  r.summary.termination = converged ? "converged" : "max iterations";
  r.summary.iterations = it;
  r.summary.message = fmt::format(
      "MAP update: {} check observations, prior the parent's (X, P) and {} covariance with X "
      "widened by a remount of {:g} mm / {:g} deg (1-sigma per axis); remount found: {:.3f} mm, "
      "{:.3f} deg",
      obs.size(), prior.joint ? "joint" : "block-diagonal", options.remount_sigma_mm,
      options.remount_sigma_deg, theta.head<3>().norm(), theta.segment<3>(3).norm() * 180.0 / kPi);
  r.stages.push_back(r.summary);
  for (const Observation& o : obs)
    r.residuals_mm.push_back(
        (o.base_T_tool * (r.tool_T_image * scaledPoint(o, r.scale)) - r.P_base).norm());
  r.noise_model = prior.noise_model;
  r.directivity = prior.directivity;  // the update's X holds the same correction
  r.gate = gate;
  return r;
}

CheckOutcome evaluateCheck(const std::vector<Observation>& obs, const CheckPrior& prior,
                           const CheckOptions& options, const GateCriteria& gate) {
  CheckOutcome out;
  out.test = testObservations(obs, prior, options);
  const CheckTest& t = out.test;
  const std::string numbers =
      fmt::format("T = {:.1f} on {} observations (k = {}, noise dof {:.1f}), threshold {:.1f} at "
                  "alpha {:g}, p = {:.3g}; power against a remount that moves the image corners "
                  "by {:g} mm {:.2f}",
                  t.statistic, t.observations, t.k, t.dof, t.threshold, options.alpha, t.p_value,
                  options.detect_mm, t.power);
  if (!obs.empty() && t.statistic > t.threshold) {
    out.verdict = CheckVerdict::Drifted;
    out.updated = updateCalibration(obs, prior, options, gate);
    std::string remount;
    if (t.remount)
      remount = fmt::format("; the remount the check sees: {:.2f} mm, {:.2f} deg",
                            t.remount->head<3>().norm(),
                            t.remount->tail<3>().norm() * 180.0 / kPi);
    out.message = fmt::format(
        "{}: the AE is not where the calibration puts it ({}{}). If the AE and the tank have "
        "not moved since the calibration, the probe has moved in its holder: the update is "
        "written; if they have moved, the check cannot tell X from P: collect again",
        toString(out.verdict), numbers, remount);
    if (t.rest_k > 0 && t.rest_p_value < options.alpha) {
      // An update would push a change of P (or worse) into X: none is written.
      out.updated.reset();
      out.message = fmt::format(
          "{}: the AE is not where the calibration puts it ({}), and a remount of the probe does "
          "not explain all of the change (the rest: {:.1f} on {} components, p = {:.3g}; by "
          "image axis lateral {:.1f}, elevational {:.1f}, axial {:.1f}): the AE or the tank has "
          "moved, or more than the probe's mount changed. No update is written: collect again "
          "('aecal collect')",
          toString(out.verdict), numbers, t.rest_statistic, t.rest_k, t.rest_p_value,
          t.rest_by_axis.x(), t.rest_by_axis.y(), t.rest_by_axis.z());
    }
  } else if (t.power >= options.power) {
    out.verdict = CheckVerdict::StillValid;
    out.message = fmt::format("{}: the AE is where the calibration puts it ({})",
                              toString(out.verdict), numbers);
  } else {
    out.verdict = CheckVerdict::CannotTell;
    out.message = fmt::format(
        "{}: no evidence of a change, but these poses would miss a remount that moves the image "
        "corners by {:g} mm too often ({}; wanted power {:g}); check with more poses (--poses) or "
        "collect again",
        toString(out.verdict), options.detect_mm, numbers, options.power);
  }
  return out;
}

CheckRun runCheck(Session& session, const CheckPrior& prior, const CheckOptions& options, const GateCriteria& gate,
                  const std::atomic<bool>* stop_flag, const ProgressFn& progress) {
  CheckRun run;
  run.session = session.run(stop_flag, progress);
  if (run.session.report.status != Status::Completed) return run;
  const JournalContents c = readJournal(session.journalPath());
  if (c.origin) run.observations.push_back(c.origin->observation);
  for (const Observation& o : run.session.dataset.observations) run.observations.push_back(o);
  keepReportedPosesIfAll(run.observations);  // the origin's too (docs/formats.md)
  run.outcome = evaluateCheck(run.observations, prior, options, gate);
  return run;
}

}  // namespace aecal::collect
