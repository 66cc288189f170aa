// RANSAC and the outlier evidence test (docs/solvers.md "RANSAC"); declarations and their
// documentation in aecal/core/ransac.hpp.
#include "aecal/core/ransac.hpp"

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

#include <Eigen/Core>

namespace aecal {
namespace detail {

Score score(const std::vector<Observation>& obs, const CalibrationResult& m,
            const NoiseSigmas& sigma, double T, const std::vector<double>& allowance_mm) {
  Score s;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const NoiseSigmas si =
        allowance_mm.empty() ? sigma : withElevationalAllowance(sigma, allowance_mm[i]);
    const double e = whitenedResidualNorm(obs[i], m.tool_T_image, m.P_base, si, m.scale);
    if (e <= T) s.inliers.push_back(i);
    s.msac += std::min(e * e, T * T);
  }
  return s;
}

std::vector<Observation> subset(const std::vector<Observation>& obs,
                                const std::vector<std::size_t>& idx) {
  std::vector<Observation> out;
  out.reserve(idx.size());
  for (std::size_t i : idx) out.push_back(obs[i]);
  return out;
}

}  // namespace detail

double chi3Survival(double t) {
  if (!(t > 0)) return 1.0;
  return std::erfc(t / std::sqrt(2.0)) + std::sqrt(2.0 / M_PI) * t * std::exp(-0.5 * t * t);
}

namespace detail {

double betaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0, d = 1.0 - qab * x / qap;
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const double dm = m, m2 = 2.0 * dm;
    double aa = dm * (b - dm) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + dm) * (qab + dm) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < kEps) break;
  }
  return h;
}

double incompleteBeta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double lbt =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  if (x < (a + 1.0) / (a + b + 2.0)) return std::exp(lbt) * betaContinuedFraction(a, b, x) / a;
  return 1.0 - std::exp(lbt) * betaContinuedFraction(b, a, 1.0 - x) / b;
}

}  // namespace detail

double whitenedNormSurvival(double t, double dof) {
  if (!(t > 0)) return 1.0;
  if (!(dof > 0) || dof > 2000.0) return chi3Survival(t);
  return detail::incompleteBeta(0.5 * dof, 1.5, dof / (dof + t * t));
}

double binomialUpperTail(std::size_t n, std::size_t j, double p) {
  if (j == 0) return 1.0;
  if (j > n) return 0.0;
  if (!(p > 0)) return 0.0;
  if (!(p < 1)) return 1.0;
  const double dn = static_cast<double>(n);
  if (static_cast<double>(j) <= dn * p) return 1.0;
  double k = static_cast<double>(j);
  double log_term = std::lgamma(dn + 1) - std::lgamma(k + 1) - std::lgamma(dn - k + 1) +
                    k * std::log(p) + (dn - k) * std::log1p(-p);
  double term = std::exp(log_term), sum = 0.0;
  const double odds = p / (1.0 - p);
  for (std::size_t m = j; m <= n && term > 0; ++m) {
    sum += term;
    if (term < 1e-16 * sum) break;
    const double dm = static_cast<double>(m);
    term *= (dn - dm) / (dm + 1.0) * odds;
  }
  return std::min(1.0, sum);
}

OutlierEvidence outlierEvidence(std::vector<double> whitened_norms, double alpha,
                                double sigma_dof) {
  OutlierEvidence ev;
  const std::size_t n = whitened_norms.size();
  if (n == 0) return ev;
  const std::size_t J = std::min(n, std::size_t{64} + 2 * ((n + 999) / 1000));
  std::partial_sort(whitened_norms.begin(), whitened_norms.begin() + static_cast<std::ptrdiff_t>(J),
                    whitened_norms.end(), std::greater<double>());
  for (std::size_t j = 1; j <= J; ++j) {
    const double e = whitened_norms[j - 1];
    if (!(e >= kOutlierScanFloor)) break;
    const double tail = binomialUpperTail(n, j, whitenedNormSurvival(e, sigma_dof));
    if (tail < ev.p_value) {
      ev.p_value = tail;
      ev.count = j;
      ev.at_sigma = e;
    }
  }
  ev.suspected = ev.p_value < alpha;
  return ev;
}

RansacResult ransac(const std::vector<Observation>& observations, const RansacOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.isValid(&why)) throw InvalidArgument(why);
  detail::checkFinite(observations);
  const std::vector<double>& allowance = options.elevational_allowance_mm;
  if (!allowance.empty() && allowance.size() != observations.size())
    throw InvalidArgument("RANSAC elevational_allowance_mm has " +
                          std::to_string(allowance.size()) + " entries for " +
                          std::to_string(observations.size()) + " observations");
  for (double a : allowance)
    if (!(a >= 0) || !std::isfinite(a))
      throw InvalidArgument("RANSAC elevational_allowance_mm: " + std::to_string(a) +
                            " must be a finite length >= 0 [mm]");

  RansacResult out;
  out.summary.solver = "ransac";
  const std::size_t n = observations.size();
  const double T = options.threshold_sigma;
  ClosedFormOptions cf;
  cf.estimate_scale = options.estimate_scale;
  cf.observability = options.observability;

  auto finish = [&]() {
    out.summary.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.summary.iterations = out.samples;
    if (out.found) out.model.stages.push_back(out.summary);
    return out;
  };

  if (n < static_cast<std::size_t>(options.min_inliers)) {
    out.summary.termination = "too few observations";
    out.summary.message = "RANSAC needs at least " + std::to_string(options.min_inliers) +
                          " observations to tell inliers from outliers, got " + std::to_string(n);
    return finish();
  }

  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  detail::Score best;
  best.msac = std::numeric_limits<double>::infinity();
  CalibrationResult best_model;
  double needed = static_cast<double>(options.max_samples);
  std::array<std::size_t, 4> idx{};
  std::vector<Observation> sample(4);

  while (out.samples < options.max_samples && out.samples < needed) {
    ++out.samples;
    for (std::size_t k = 0; k < 4; ++k) {
      do {
        idx[k] = pick(rng);
      } while (std::find(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(k), idx[k]) !=
               idx.begin() + static_cast<std::ptrdiff_t>(k));
      sample[k] = observations[idx[k]];
    }
    CalibrationResult m = solveClosedForm(sample, cf);
    if (!m.observability.observable) {
      ++out.degenerate_samples;
      continue;
    }
    detail::Score s =
        detail::score(observations, m, options.sigma, T, options.elevational_allowance_mm);
    if (s.msac >= best.msac) continue;
    // Local optimisation: refit on the consensus while it improves the score.
    for (int l = 0; l < options.local_iterations && s.inliers.size() >= 4; ++l) {
      CalibrationResult refit = solveClosedForm(detail::subset(observations, s.inliers), cf);
      if (!refit.observability.observable) break;
      detail::Score s2 =
          detail::score(observations, refit, options.sigma, T, options.elevational_allowance_mm);
      if (s2.msac >= s.msac) break;
      s = std::move(s2);
      m = std::move(refit);
    }
    best = std::move(s);
    best_model = std::move(m);
    const double w = static_cast<double>(best.inliers.size()) / static_cast<double>(n);
    const double p_all_inliers = std::pow(w, 4.0);
    needed = p_all_inliers >= 1.0 ? 0.0
             : p_all_inliers <= 0.0
                 ? static_cast<double>(options.max_samples)
                 : std::log(1.0 - options.confidence) / std::log(1.0 - p_all_inliers);
  }

  char buf[200];
  if (best.inliers.size() < static_cast<std::size_t>(options.min_inliers)) {
    out.summary.termination = "no consensus";
    std::snprintf(buf, sizeof buf,
                  "no model agreed with %d or more of %zu observations within %.2f sigma after "
                  "%d samples (%d degenerate); check the noise sigmas or the data",
                  options.min_inliers, n, T, out.samples, out.degenerate_samples);
    out.summary.message = buf;
    return finish();
  }

  // Final model: closed form on the consensus, residuals and rejections over all observations.
  out.inliers = best.inliers;
  out.model = solveClosedForm(detail::subset(observations, out.inliers), cf);
  if (!out.model.observability.observable) out.model = best_model;
  out.model.residuals_mm.clear();
  for (const Observation& o : observations) {
    out.model.residuals_mm.push_back(
        baseResidualMm(o, out.model.tool_T_image, out.model.P_base, out.model.scale).norm());
  }
  for (std::size_t i = 0, j = 0; i < n; ++i) {
    if (j < out.inliers.size() && out.inliers[j] == i) {
      ++j;
    } else {
      out.rejected.push_back(i);
    }
  }
  out.model.rejected = out.rejected;
  out.found = true;
  out.summary.converged = true;
  out.summary.termination = "converged";
  out.summary.initial_cost = static_cast<double>(n);
  out.summary.final_cost = best.msac;
  std::snprintf(buf, sizeof buf,
                "%zu of %zu observations are inliers within %.2f sigma (%zu rejected) after %d "
                "samples (%d degenerate); cost = MSAC sum min(e^2, T^2) [sigma^2]",
                out.inliers.size(), n, T, out.rejected.size(), out.samples, out.degenerate_samples);
  out.summary.message = buf;
  return finish();
}

}  // namespace aecal
