#pragma once
/// \file
/// RANSAC for B_i X p_i = P (paper Eq. 3): find the observations that agree with one X and P,
/// so a few bad segmentations (an AE echo picked on the wrong element, a reading taken while
/// the arm was still moving) cannot drag the calibration. Header-only, Eigen only.
///
/// Method (MSAC scoring with local optimisation, Torr & Zisserman 2000; Chum et al. 2003):
///  1. Draw 4 distinct observations (the minimal set: 12 unknowns, 3 equations each) and solve
///     them with the closed form; a sample the closed form calls unobservable (rank check of
///     observability.hpp) is degenerate and skipped.
///  2. Score the model by sum_i min(e_i^2, T^2), e_i the whitened image-frame residual
///     (uncertainty.hpp) and T the inlier threshold in sigmas.
///  3. When a model beats the best so far, re-solve on its inliers and re-score, up to
///     `local_iterations` times: a 4-point model amplifies the noise, the refit does not.
///  4. Stop after N = log(1 - confidence) / log(1 - w^4) samples, w the best inlier ratio.
///  5. The model is the closed form on the final inliers; everything else is `rejected`.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "aecal/core/closed_form.hpp"
#include "aecal/core/dataset.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/result.hpp"
#include "aecal/core/uncertainty.hpp"

namespace aecal {

/// `sigma` with `allowance_mm` added in quadrature to its elevational sigma: the noise of an
/// observation that may sit that far off the plane by design.
inline NoiseSigmas withElevationalAllowance(NoiseSigmas sigma, double allowance_mm) {
  sigma.elevational_mm = std::hypot(sigma.elevational_mm, allowance_mm);
  return sigma;
}

/// Options of ransac().
struct RansacOptions {
  NoiseSigmas sigma;  ///< image-frame noise that defines the inlier threshold [mm]
  /// Inlier threshold T on the whitened residual norm (sigmas). The default 4.03 is the 99.9 %
  /// quantile of a chi distribution with 3 DOF: one true inlier in a thousand is lost.
  double threshold_sigma = kChi3Sigma999;
  int max_samples = 2000;     ///< hard cap on minimal samples drawn
  double confidence = 0.999;  ///< probability of drawing at least one all-inlier sample
  int local_iterations = 3;   ///< refits on the inliers of each new best model
  /// Fewest inliers a consensus needs: more than the minimal 4, so the model is checked by
  /// observations it was not fitted to.
  int min_inliers = 6;
  /// Per observation, an elevational error it may have by design, added in quadrature to
  /// sigma.elevational_mm (withElevationalAllowance); empty: none. calibrate() passes the
  /// directivity shift of an uncorrected searched collection (docs/solvers.md "Outliers").
  std::vector<double> elevational_allowance_mm;
  std::uint64_t seed = 1;       ///< for the sample draws (same seed, same result)
  bool estimate_scale = false;  ///< solve the minimal sets with lateral/axial scale
  /// Observability thresholds for the minimal samples' rank check.
  ObservabilityOptions observability;

  /// True when every field is usable; otherwise `why` (if given) says which and why.
  bool isValid(std::string* why = nullptr) const {
    auto fail = [&](const std::string& m) {
      if (why) *why = m;
      return false;
    };
    if (!sigma.isValid(why)) return false;
    if (!(threshold_sigma > 0) || !std::isfinite(threshold_sigma)) {
      return fail("RANSAC threshold_sigma = " + std::to_string(threshold_sigma) + " must be > 0");
    }
    if (max_samples < 1) return fail("RANSAC max_samples must be >= 1");
    if (!(confidence > 0 && confidence < 1)) {
      return fail("RANSAC confidence = " + std::to_string(confidence) + " must be in (0, 1)");
    }
    if (min_inliers < 5) {
      return fail("RANSAC min_inliers = " + std::to_string(min_inliers) +
                  " must be >= 5 (4 are fitted exactly by the minimal set)");
    }
    if (local_iterations < 0) return fail("RANSAC local_iterations must be >= 0");
    return true;
  }
};

/// What ransac() found.
struct RansacResult {
  bool found = false;  ///< a consensus of at least min_inliers observations was found
  /// Closed form on the inliers (residuals_mm over all observations, input order), with
  /// `rejected` filled and a "ransac" stage appended; meaningful only when `found`.
  CalibrationResult model;
  std::vector<std::size_t> inliers;   ///< 0-based, ascending
  std::vector<std::size_t> rejected;  ///< 0-based, ascending: the complement of inliers
  int samples = 0;                    ///< minimal samples drawn
  int degenerate_samples = 0;         ///< of which the closed form found unobservable
  SolverSummary summary;              ///< solver "ransac"
};

namespace detail {

struct Score {
  double msac = 0;                   ///< sum min(e^2, T^2)
  std::vector<std::size_t> inliers;  ///< e <= T
};

/// `allowance_mm`: empty, or one elevational allowance per observation (RansacOptions).
Score score(const std::vector<Observation>& obs, const CalibrationResult& m,
            const NoiseSigmas& sigma, double T, const std::vector<double>& allowance_mm = {});

std::vector<Observation> subset(const std::vector<Observation>& obs,
                                const std::vector<std::size_t>& idx);

}  // namespace detail

/// P(|e| > t) for the whitened residual norm of an inlier (chi distribution, 3 dof):
/// erfc(t / sqrt 2) + sqrt(2 / pi) t exp(-t^2 / 2).
double chi3Survival(double t);

namespace detail {
/// Continued fraction of the regularized incomplete beta function (modified Lentz; Press et
/// al., Numerical Recipes 3rd ed., 6.4).
double betaContinuedFraction(double a, double b, double x);

/// Regularized incomplete beta I_x(a, b).
double incompleteBeta(double a, double b, double x);
}  // namespace detail

/// P(|e| > t) for the norm of a 3-vector whitened by sigmas estimated with `dof` degrees of
/// freedom: |e|^2 / 3 ~ F(3, dof), so P = I_{dof / (dof + t^2)}(dof / 2, 3 / 2). Heavier
/// tailed than chi3Survival (its limit for dof -> infinity, used above 2000 dof): a sigma
/// estimated from 11 dof is ~20 % off, which makes 3.5 true sigmas look like 4.4.
double whitenedNormSurvival(double t, double dof);

/// P(M >= j) for M ~ Binomial(n, p). Returns 1 when j <= n p (the tail is then >= ~1/2 and the
/// exact value is not needed by its caller); else sums the pmf from j up, in logs.
double binomialUpperTail(std::size_t n, std::size_t j, double p);

/// The outlier trigger of the default pipeline (docs/solvers.md "Outliers"): are there more
/// large residuals than chance predicts at this n? For each j = 1..J (J = min(n, 64 +
/// 2 ceil(n / 1000))) with e_(j), the j-th largest whitened residual norm, at or above
/// kOutlierScanFloor sigma, the probability that j or more of n inliers reach e_(j) is the
/// binomial tail P(M >= j), M ~ Bin(n, Q(e_(j))), Q = chi3Survival (whitenedNormSurvival when
/// the sigmas were estimated from the same data). The smallest of these
/// tails is the evidence; outliers are suspected when it is below `alpha`. Unlike "some
/// residual exceeds 4.03 sigma" (true, by design, for 0.1 % of inliers and so for ~100 of
/// 10^5 clean observations), this asks the question at every n: with alpha = 1e-3 a single
/// residual must reach 4.7 sigma at n = 14 and 6.3 sigma at 10^5 (two: 3.7 and 5.7 sigma
/// each; ten at 10^5: 4.9 sigma). The floor keeps the scan on the tail: the bulk of the
/// residuals says how large the noise is, not whether there are outliers.
struct OutlierEvidence {
  bool suspected = false;
  double p_value = 1.0;   ///< the smallest tail
  std::size_t count = 0;  ///< the j that gave it: that many residuals at or above `at_sigma`
  double at_sigma = 0;    ///< e_(j)
};

/// Residuals below this many sigmas are not scanned (chi-3 tail 2.9 %).
inline constexpr double kOutlierScanFloor = 3.0;

/// `sigma_dof`: degrees of freedom of the sigmas the norms were whitened with (0 = known
/// sigmas: chi-3 tail; else whitenedNormSurvival).
OutlierEvidence outlierEvidence(std::vector<double> whitened_norms, double alpha,
                                double sigma_dof = 0.0);

/// RANSAC over minimal sets of 4 observations (see the file comment). Needs at least
/// `min_inliers` observations; with fewer, or when no sample reaches a consensus, `found` is
/// false and the summary says why. Never throws for bad data; throws InvalidArgument for
/// invalid options or a non-finite observation.
RansacResult ransac(const std::vector<Observation>& observations,
                    const RansacOptions& options = {});

}  // namespace aecal
