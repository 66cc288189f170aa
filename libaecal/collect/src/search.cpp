#include "aecal/collect/search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "aecal/core/directivity.hpp"  // counterCeilingTc
#include "aecal/core/error.hpp"

namespace aecal::collect {
namespace {

/// Bookkeeping shared by both strategies: move, read, count, remember.
class Sampler {
 public:
  /// `dark_reads` > 0: stop reading a position after that many frames if they all read TC 0.
  Sampler(SearchAxis& axis, SearchOutcome& outcome, int dark_reads = 0)
      : axis_(axis), out_(outcome), dark_reads_(dark_reads) {}

  /// Move to s (if not there), read `reads` frames, record and return the sample.
  AxisSample at(double s_mm, int reads) {
    if (!has_position_ || std::abs(s_mm - commanded_mm_) > 1e-9) {
      measured_mm_ = axis_.moveTo(s_mm);
      commanded_mm_ = s_mm;
      has_position_ = true;
      ++out_.moves;
    } else if (!has_measured_) {
      measured_mm_ = s_mm;
    }
    has_measured_ = true;
    const int first = dark_reads_ > 0 ? std::min(dark_reads_, reads) : reads;
    double tc = axis_.readTc(first);
    int n = first;
    if (tc > 0 && reads > first) {
      tc = (tc * first + axis_.readTc(reads - first) * (reads - first)) / reads;
      n = reads;
    }
    AxisSample sample{measured_mm_, tc, n};
    out_.reads += n;
    out_.samples.push_back(sample);
    return sample;
  }

  /// Start position: the engine put the probe there, no move.
  void startAt(double s_mm) {
    commanded_mm_ = s_mm;
    measured_mm_ = s_mm;
    has_position_ = true;
  }

  /// Move without reading (the final "move to the best one").
  double moveOnly(double s_mm) {
    if (std::abs(s_mm - commanded_mm_) > 1e-9) {
      measured_mm_ = axis_.moveTo(s_mm);
      commanded_mm_ = s_mm;
      ++out_.moves;
    }
    return measured_mm_;
  }

  /// Send the current position again (the arm lands within its repeatability of a command).
  void recommand() {
    measured_mm_ = axis_.moveTo(commanded_mm_);
    ++out_.moves;
  }

  double commanded() const { return commanded_mm_; }

 private:
  SearchAxis& axis_;
  SearchOutcome& out_;
  double commanded_mm_ = 0;
  double measured_mm_ = 0;
  bool has_position_ = false;
  bool has_measured_ = false;
  int dark_reads_ = 0;
};

std::string notFoundMessage(const SearchOutcome& o, double limit_mm) {
  return fmt::format(
      "the AE was not found within {:.1f} mm along the image y axis (TC stayed 0 over {} "
      "positions, {} AE frames). At large angles the AE may be too insensitive: raise the AE "
      "board's sensitivity (or lower its threshold), check the AE is in the water and faces the "
      "probe, or move the probe so that the AE lies ahead of it along +y",
      limit_mm, o.samples.size(), o.reads);
}

void validate(const SearchOptions& o) {
  if (!(o.limit_mm > 0) || !(o.coarse_step_mm > 0) || !(o.fine_step_mm > 0) || o.fine_samples < 2 ||
      o.paper_reads_per_sample < 1 || o.fast_reads_per_sample < 1 || !(o.fast_beam_sigma_mm > 0) ||
      !(o.fast_accept_mm > 0) || !(o.fast_recommand_mm > 0) || o.fast_sigma_hint_mm < 0 ||
      o.fast_max_samples < 3 || !(o.paper_last_halved_step_mm > 0) || !(o.fast_fit_floor_tc >= 0) ||
      o.fast_dark_reads < 0 || !(o.fast_sweep_sd_mm > 0) || !(o.fast_sweep_flank_sigmas > 0) ||
      !(o.fast_sweep_min_speed_mm_per_s > 0) ||
      !(o.fast_sweep_max_speed_mm_per_s >= o.fast_sweep_min_speed_mm_per_s) ||
      !(o.fast_prior_peak_tc > 0) || o.fast_max_sweeps < 1 || !(o.expected_peak_mm >= 0)) {
    throw InvalidArgument(
        fmt::format("SearchOptions: every length must be > 0, fine_samples >= 2, reads >= 1 and "
                    "fast_max_samples >= 3 (limit_mm={}, coarse_step_mm={}, fine_step_mm={}, "
                    "fine_samples={}, fast_beam_sigma_mm={}, fast_max_samples={})",
                    o.limit_mm, o.coarse_step_mm, o.fine_step_mm, o.fine_samples,
                    o.fast_beam_sigma_mm, o.fast_max_samples));
  }
}

}  // namespace

std::vector<AxisSample> SearchAxis::sweep(
    double, double, const std::function<bool(const std::vector<AxisSample>&)>&) {
  throw InvalidArgument("this search axis cannot sweep (canSweep() is false): move and read");
}

GaussianFit fitGaussian(const std::vector<AxisSample>& samples, double sigma_prior_mm) {
  // Samples at the counter's ceiling only say the TC is above it (core/directivity.hpp).
  std::vector<double> tcs;
  for (const auto& s : samples) tcs.push_back(s.tc);
  const double ceiling = counterCeilingTc(tcs);
  std::vector<AxisSample> lit;
  for (const auto& s : samples)
    if (s.tc > 0 && s.tc < ceiling) lit.push_back(s);
  GaussianFit fit;
  if (lit.size() < 2) return fit;
  // Centre s for conditioning: the fit is exact for any shift.
  double wsum = 0, s0 = 0;
  for (const auto& s : lit) {
    wsum += s.tc * s.reads;
    s0 += s.tc * s.reads * s.s_mm;
  }
  s0 /= wsum;
  double spread = 0;
  for (const auto& s : lit) spread = std::max(spread, std::abs(s.s_mm - s0));
  if (spread < 1e-6) return fit;  // all samples at one position

  // Three-parameter fit needs three distinct positions; otherwise fix the curvature.
  int distinct = 0;
  {
    std::vector<double> pos;
    for (const auto& s : lit) pos.push_back(s.s_mm);
    std::sort(pos.begin(), pos.end());
    distinct = 1;
    for (std::size_t i = 1; i < pos.size(); ++i)
      if (pos[i] - pos[i - 1] > 1e-3) ++distinct;
  }
  const bool full = distinct >= 3;
  const Eigen::Index n = static_cast<Eigen::Index>(lit.size());
  const Eigen::Index m = full ? 3 : 2;
  const double c_fixed = -1.0 / (2.0 * sigma_prior_mm * sigma_prior_mm);
  Eigen::MatrixXd A(n, m);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& s = lit[static_cast<std::size_t>(i)];
    const double w = std::sqrt(s.tc * s.reads);  // sqrt of inverse variance of log TC
    const double u = s.s_mm - s0;
    A(i, 0) = w;
    A(i, 1) = w * u;
    if (full) A(i, 2) = w * u * u;
    b(i) = w * (std::log(s.tc) - (full ? 0.0 : c_fixed * u * u));
  }
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  const double c = full ? x(2) : c_fixed;
  if (!(c < 0) || !std::isfinite(x(1))) return fit;
  fit.ok = true;
  fit.mu_mm = s0 - x(1) / (2.0 * c);
  fit.sigma_mm = std::sqrt(-1.0 / (2.0 * c));
  const double u_mu = fit.mu_mm - s0;
  fit.peak_tc = std::exp(x(0) + x(1) * u_mu + c * u_mu * u_mu);
  // Covariance of (a, b[, c]) = (A^T A)^-1 (the rows are weighted by the inverse standard
  // deviation); mu - s0 = -b / (2c): gradient (0, -1/(2c), b/(2c^2)).
  const Eigen::MatrixXd AtA = A.transpose() * A;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(AtA);
  if (lu.isInvertible()) {
    const Eigen::MatrixXd C = lu.inverse();
    Eigen::VectorXd g = Eigen::VectorXd::Zero(m);
    g(1) = -1.0 / (2.0 * c);
    if (full) g(2) = x(1) / (2.0 * c * c);
    double var = g.dot(C * g);
    if (n > m + 2) {
      const double chi2 = (A * x - b).squaredNorm() / static_cast<double>(n - m);
      var *= std::max(1.0, chi2);
    }
    fit.mu_sd_mm = var > 0 ? std::sqrt(var) : 0.0;
  }
  return fit;
}

SearchOutcome PaperSearch::search(SearchAxis& axis, const SearchOptions& opt) {
  validate(opt);
  SearchOutcome out;
  Sampler sampler(axis, out);
  const int reads = opt.paper_reads_per_sample;
  double step = opt.coarse_step_mm;
  double s = 0;
  sampler.startAt(0);
  double prev = sampler.at(s, reads).tc;
  bool lit = prev > 0;
  // Bound the whole search: the limit plus the back-offs it can make (each halving halves them).
  const int max_positions = static_cast<int>(std::ceil(opt.limit_mm / opt.fine_step_mm)) + 16;
  while (static_cast<int>(out.samples.size()) < max_positions) {
    if (s + step > opt.limit_mm) break;  // AE not met (or TC still rising) within the limit
    s += step;
    const double tc = sampler.at(s, reads).tc;
    lit = lit || tc > 0;
    if (prev > 0 && tc < prev) {
      // Past the peak: back by twice the step, then halve it (paper).
      s -= 2 * step;
      if (step <= opt.paper_last_halved_step_mm * (1 + 1e-9)) {
        // Final scan: fine_samples TC values fine_step apart, then move to the largest.
        // TC is an integer count and the beam is flat near its peak (at the focus 120 counts
        // fall by less than one count within 0.07 mm), so several positions often tie: the
        // middle of the tied positions, not the first one scanned (which stops short of the
        // peak by half the tied run on every observation, a shared error no residual shows;
        // docs/solvers.md "Mid-plane systematic").
        std::vector<std::pair<double, double>> scan;  // (commanded s, TC)
        for (int k = 0; k < opt.fine_samples; ++k) {
          const double sk = s + k * opt.fine_step_mm;
          scan.emplace_back(sk, sampler.at(sk, reads).tc);
        }
        auto largest = [&scan] {
          return std::max_element(scan.begin(), scan.end(),
                                  [](const auto& a, const auto& b) { return a.second < b.second; });
        };
        const double top = largest()->second;
        double tied_sum = 0;
        int tied = 0;
        for (const auto& [sk, tc_k] : scan)
          if (tc_k == top) {
            tied_sum += sk;
            ++tied;
          }
        const double best_cmd = tied_sum / tied;
        // Read once where the probe is left: a TC profile ends where its search stopped, as the
        // fast search's does (the solve compares it with the profile's fitted peak,
        // docs/solvers.md "Mid-plane systematic").
        sampler.at(best_cmd, reads);
        out.found = true;
        out.s_best_mm = best_cmd;
        out.tc_best = top;
        return out;
      }
      step /= 2;
      prev = sampler.at(s, reads).tc;
    } else {
      prev = tc;
    }
  }
  out.found = false;
  out.message = lit ? fmt::format(
                          "TC did not peak within {:.1f} mm along the image y axis ({} positions): "
                          "the AE signal is unstable or the beam is wider than expected; check the "
                          "AE board's threshold and that nothing moves in the tank",
                          opt.limit_mm, out.samples.size())
                    : notFoundMessage(out, opt.limit_mm);
  return out;
}

SearchOutcome FastSearch::search(SearchAxis& axis, const SearchOptions& opt) {
  validate(opt);
  if (sweepsFirst(opt, axis.canSweep())) return sweepSearch(axis, opt);
  SearchOutcome out;
  Sampler sampler(axis, out, opt.fast_dark_reads);
  const int reads = opt.fast_reads_per_sample;
  const double sigma0 = opt.fast_sigma_hint_mm > 0 ? opt.fast_sigma_hint_mm
                        : sigma_mm_ > 0            ? sigma_mm_
                                                   : opt.fast_beam_sigma_mm;
  const double flank = std::sqrt(2.0) * sigma0;
  // Faint positions are dark for the fit (fast_fit_floor_tc): censoring biases their mean.
  auto lit = [&](const AxisSample& a) { return a.tc > 0 && a.tc >= opt.fast_fit_floor_tc; };
  auto fitLit = [&]() {
    std::vector<AxisSample> v;
    for (const auto& a : out.samples)
      if (lit(a)) v.push_back(a);
    return fitGaussian(v, sigma0);
  };

  // 1. Coarse steps until the beam is lit.
  double s = 0;
  sampler.startAt(0);
  AxisSample first = sampler.at(s, reads);
  while (!(first.tc > 0)) {
    if (s + opt.coarse_step_mm > opt.limit_mm) {
      out.message = notFoundMessage(out, opt.limit_mm);
      return out;
    }
    s += opt.coarse_step_mm;
    first = sampler.at(s, reads);
  }
  const double s_lit = sampler.commanded();
  const int budget = static_cast<int>(out.samples.size()) + opt.fast_max_samples;
  auto room = [&] { return static_cast<int>(out.samples.size()) < budget; };

  // 2. The far flank: the first TC says how far below the peak we are (with the remembered A),
  //    the search direction says on which side (+s).
  double to_peak = flank;
  if (peak_tc_ > first.tc)
    to_peak = std::min(sigma0 * std::sqrt(2.0 * std::log(peak_tc_ / first.tc)), 2.5 * sigma0);
  // From a faint first position (below the fit floor) the peak itself is the better target:
  // the far flank lies up to 4 sigma ahead, beyond the beam when the width prior is too large.
  AxisSample second = sampler.at(s_lit + to_peak + (lit(first) ? flank : 0.0), reads);
  if (!lit(second)) {
    // Dark: the peak lies between, or we started on the far flank; look back.
    second = sampler.at(s_lit - flank, reads);
  }

  // 3. Move to the fitted peak until the refit agrees with where the probe is.
  auto lo_hi = [&]() {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& a : out.samples)
      if (lit(a)) {
        lo = std::min(lo, a.s_mm);
        hi = std::max(hi, a.s_mm);
      }
    if (lo > hi) lo = hi = s_lit;  // only faint positions so far: probe around the first
    return std::pair{lo, hi};
  };
  GaussianFit fit = fitLit();
  AxisSample here = out.samples.back();
  bool accepted = false;
  int peak_visits = 0, walk = 0;
  // The nearest dark (or faint) position beyond the lit ones on each side: the beam ends
  // before it, so a probe on that side goes at most half way there (bisection on the edge).
  auto darkBeyond = [&](double lo, double hi, bool above) {
    std::optional<double> edge;
    for (const auto& a : out.samples) {
      if (lit(a)) continue;
      if (above && a.s_mm > hi && (!edge || a.s_mm < *edge)) edge = a.s_mm;
      if (!above && a.s_mm < lo && (!edge || a.s_mm > *edge)) edge = a.s_mm;
    }
    return edge;
  };
  while (room()) {
    const auto [lo, hi] = lo_hi();
    if (!fit.ok) {
      // One lit position (or none, only faint ones): the brightest position so far says where
      // the beam is (faint ones included: they tell the direction, not the shape). Step away
      // from it towards the side it is brightest on (ahead, +s, when it is alone), a smaller
      // step each time a probe comes out dark (the beam is narrower or dimmer than assumed).
      const AxisSample* best = nullptr;
      double pos_lo = std::numeric_limits<double>::infinity(), pos_hi = -pos_lo;
      for (const auto& a : out.samples) {
        if (!(a.tc > 0)) continue;
        if (!best || a.tc > best->tc) best = &a;
        pos_lo = std::min(pos_lo, a.s_mm);
        pos_hi = std::max(pos_hi, a.s_mm);
      }
      const double from = best ? best->s_mm : s_lit;
      const double d = flank * std::pow(0.5, 1 + walk / 2);
      double target;
      if (!best || pos_hi - pos_lo < 1e-6 || from >= pos_hi - 1e-6)
        target = walk % 2 == 0 ? from + d : from - d;  // alone or the highest: ahead first
      else if (from <= pos_lo + 1e-6)
        target = walk % 2 == 0 ? from - d : from + d;  // the lowest: behind first
      else
        target = walk % 2 == 0 ? from + 0.5 * d : from - 0.5 * d;  // inside: around it
      here = sampler.at(target, reads);
      if (!lit(here)) ++walk;
      fit = fitLit();
      continue;
    }
    // The model is trusted only near the data: no far extrapolation.
    const double mu = std::clamp(fit.mu_mm, lo - 2 * sigma0, hi + 2 * sigma0);
    const double sig = std::clamp(fit.sigma_mm, 0.5 * sigma0, 2.0 * sigma0);
    // Peak position and width trade off unless both flanks are sampled: make sure a lit
    // sample lies at least sigma / 2 on each side of the peak.
    // A sample beyond 2.2 sigma (TC < 9 % of the peak) carries almost no weight: it does not
    // count as a flank.
    bool below = false, above = false;
    for (const auto& a : out.samples) {
      if (!lit(a) || std::abs(a.s_mm - mu) > 2.2 * sig) continue;
      below = below || a.s_mm < mu - 0.5 * sig;
      above = above || a.s_mm > mu + 0.5 * sig;
    }
    if (!below || !above) {
      // The flank sqrt(2) sigma from the peak, but no further than sqrt(2) sigma0 beyond the
      // lit positions (a peak fitted with the prior width from two positions can be far off)
      // and at most half way to a dark position on that side.
      const bool up = below;
      const double d = std::sqrt(2.0) * sig;
      double target = up ? std::min(mu + d, hi + flank) : std::max(mu - d, lo - flank);
      if (const auto edge = darkBeyond(lo, hi, up))
        target = up ? std::min(target, 0.5 * (hi + *edge)) : std::max(target, 0.5 * (lo + *edge));
      here = sampler.at(target, reads);
      fit = fitLit();
      continue;
    }
    if (lit(here) && std::abs(mu - here.s_mm) <= opt.fast_accept_mm && out.samples.size() >= 3) {
      accepted = true;
      break;
    }
    if (peak_visits == 2) break;  // the fit is as good as the noise allows: go there, stop
    here = sampler.at(mu, reads);
    ++peak_visits;
    fit = fitLit();
  }
  if (fit.ok && !lit(here)) {
    // Out of budget on a dark position: one last look at the fitted peak.
    const auto [lo, hi] = lo_hi();
    here = sampler.at(std::clamp(fit.mu_mm, lo - sigma0, hi + sigma0), reads);
    accepted = lit(here);
  }
  if (!fit.ok || !lit(here)) {
    out.message = fmt::format(
        "TC did not form a peak along the image y axis after {} positions (last TC {:.0f}): "
        "the AE signal is unstable; check the AE board's threshold and that nothing moves in "
        "the tank",
        out.samples.size(), out.samples.back().tc);
    return out;
  }
  if (!accepted) {
    // Out of budget: go to the last fit's peak.
    const auto [lo, hi] = lo_hi();
    here = sampler.at(std::clamp(fit.mu_mm, lo - sigma0, hi + sigma0), reads);
  }
  // 4. The arm lands within its repeatability of a command: if it reports a position further
  //    than fast_recommand_mm from the peak, command it again (twice at most).
  const double mu = std::clamp(fit.mu_mm, here.s_mm - 1.0, here.s_mm + 1.0);
  for (int k = 0; k < 2 && std::abs(here.s_mm - mu) > opt.fast_recommand_mm; ++k) {
    if (std::abs(sampler.commanded() - mu) > 1e-9) {
      here = sampler.at(mu, reads);
    } else {
      sampler.recommand();
      here = sampler.at(sampler.commanded(), reads);
    }
  }
  if (fit.ok && out.samples.size() >= 3) {
    sigma_mm_ =
        std::clamp(fit.sigma_mm, 0.25 * opt.fast_beam_sigma_mm, 4.0 * opt.fast_beam_sigma_mm);
    peak_tc_ = fit.peak_tc;
  }
  out.found = true;
  out.s_best_mm = here.s_mm;
  out.tc_best = here.tc;
  out.fitted_sigma_mm = fit.sigma_mm;
  if (fit.ok && out.samples.size() >= 3) out.peak_mm = fit.mu_mm;
  return out;
}

SearchOutcome FastSearch::sweepSearch(SearchAxis& axis, const SearchOptions& opt) {
  validate(opt);
  SearchOutcome out;
  const double sigma0 = opt.fast_sigma_hint_mm > 0 ? opt.fast_sigma_hint_mm
                        : sigma_mm_ > 0            ? sigma_mm_
                                                   : opt.fast_beam_sigma_mm;
  const double sd_goal = opt.fast_sweep_sd_mm;
  const double flank = opt.fast_sweep_flank_sigmas;
  auto lit = [&](const AxisSample& a) { return a.tc > 0 && a.tc >= opt.fast_fit_floor_tc; };
  // v = f sqrt(2 pi) A sd^2 / sigma (SearchOptions::fast_sweep_sd_mm).
  auto speedFor = [&](double peak, double sigma) {
    const double f = 1.0 / std::max(1e-3, axis.framePeriodS());
    return std::clamp(f * std::sqrt(2.0 * M_PI) * peak * sd_goal * sd_goal / sigma,
                      opt.fast_sweep_min_speed_mm_per_s, opt.fast_sweep_max_speed_mm_per_s);
  };
  auto fitOf = [&](const std::vector<AxisSample>& extra) {
    std::vector<AxisSample> v;
    for (const auto& a : out.samples)
      if (lit(a)) v.push_back(a);
    for (const auto& a : extra)
      if (lit(a)) v.push_back(a);
    return fitGaussian(v, sigma0);
  };
  // Confident: a three-parameter fit within sd_goal, lit samples on both flanks (beyond half a
  // width from the peak, within 2.2 widths: further out they weigh nothing) and a sane width.
  auto confident = [&](const GaussianFit& f, const std::vector<AxisSample>& extra) {
    if (!f.ok || !(f.mu_sd_mm > 0) || f.mu_sd_mm > sd_goal) return false;
    if (f.sigma_mm < 0.4 * sigma0 || f.sigma_mm > 3.0 * sigma0) return false;
    bool below = false, above = false;
    auto look = [&](const AxisSample& a) {
      if (!lit(a) || std::abs(a.s_mm - f.mu_mm) > 2.2 * f.sigma_mm) return;
      below = below || a.s_mm < f.mu_mm - 0.5 * f.sigma_mm;
      above = above || a.s_mm > f.mu_mm + 0.5 * f.sigma_mm;
    };
    for (const auto& a : out.samples) look(a);
    for (const auto& a : extra) look(a);
    return below && above;
  };
  auto append = [&](const std::vector<AxisSample>& v) {
    out.samples.insert(out.samples.end(), v.begin(), v.end());
    out.reads += static_cast<int>(v.size());
    ++out.moves;
  };

  double peak0 = peak_tc_ > 0 ? peak_tc_ : opt.fast_prior_peak_tc;
  double here = 0;
  // 1. Out along +s: towards a little beyond the expected peak (else the limit), stopped once
  //    the fit is confident, or when the beam lies 3 widths behind (passed), or when nothing
  //    lit has been seen for the whole planned travel.
  {
    const double end = opt.expected_peak_mm > 0
                           ? std::min(opt.limit_mm, opt.expected_peak_mm + 3.0 * sigma0 + 1.0)
                           : opt.limit_mm;
    const auto v = axis.sweep(end, speedFor(peak0, sigma0), [&](const std::vector<AxisSample>& sw) {
      const AxisSample& last = sw.back();
      double last_lit = -std::numeric_limits<double>::infinity();
      for (const auto& a : sw)
        if (lit(a)) last_lit = a.s_mm;
      if (std::isfinite(last_lit) && last.s_mm - last_lit > 3.0 * sigma0) return false;
      const GaussianFit f = fitOf(sw);
      return !(confident(f, sw) && last.s_mm > f.mu_mm + flank * f.sigma_mm);
    });
    append(v);
    if (!v.empty()) here = v.back().s_mm;
  }
  // Nothing lit on the way (a large miss of the prediction): on to the limit, faster (frames
  // a width apart still see a beam 4 widths wide), stopping at the first lit frame.
  auto anyLit = [&] {
    return std::any_of(out.samples.begin(), out.samples.end(),
                       [&](const AxisSample& a) { return a.tc > 0; });
  };
  if (!anyLit() && here < opt.limit_mm - 1e-6) {
    const double f = 1.0 / std::max(1e-3, axis.framePeriodS());
    const auto v =
        axis.sweep(opt.limit_mm, std::max(speedFor(peak0, sigma0), sigma0 * f),
                   [&](const std::vector<AxisSample>& sw) { return !(sw.back().tc > 0); });
    append(v);
    if (!v.empty()) here = v.back().s_mm;
  }
  if (!anyLit()) {
    out.message = notFoundMessage(out, opt.limit_mm);
    return out;
  }
  // 2. Back and forth through the beam until the fit is confident. Every search meets the goal:
  // keeping a first pass within 1.5 times it saved 0.3 s per observation but left a tail of
  // searches 1.5 times as uncertain, which set the worst case (docs/collect.md).
  GaussianFit fit = fitOf({});
  while (!confident(fit, {}) && out.moves < opt.fast_max_sweeps) {
    double centre, sigma, peak;
    if (fit.ok) {
      centre = fit.mu_mm;
      sigma = std::clamp(fit.sigma_mm, 0.5 * sigma0, 2.0 * sigma0);
      peak = std::max(fit.peak_tc, 1.0);
    } else {
      const auto best =
          std::max_element(out.samples.begin(), out.samples.end(),
                           [](const AxisSample& a, const AxisSample& b) { return a.tc < b.tc; });
      centre = best->s_mm;
      sigma = sigma0;
      peak = std::max(best->tc, 1.0);
    }
    const double end = here > centre ? centre - 2.5 * sigma : centre + 2.5 * sigma;
    const auto v = axis.sweep(end, speedFor(peak, sigma), [&](const std::vector<AxisSample>& sw) {
      const GaussianFit f = fitOf(sw);
      if (!confident(f, sw)) return true;
      const double past = here > centre ? f.mu_mm - sw.back().s_mm : sw.back().s_mm - f.mu_mm;
      return past < flank * f.sigma_mm;
    });
    append(v);
    if (!v.empty()) here = v.back().s_mm;
    fit = fitOf({});
  }
  if (!fit.ok) {
    out.message = fmt::format(
        "TC did not form a peak along the image y axis over {} moves through the beam ({} AE "
        "frames): the AE signal is unstable; check the AE board's threshold and that nothing "
        "moves in the tank",
        out.moves, out.reads);
    return out;
  }
  // 3. Record the lit frame nearest the peak (its pose is moved onto the peak by the engine).
  const AxisSample* rec = nullptr;
  for (const auto& a : out.samples)
    if (a.tc > 0 && a.frame >= 0 &&
        (!rec || std::abs(a.s_mm - fit.mu_mm) < std::abs(rec->s_mm - fit.mu_mm)))
      rec = &a;
  if (!rec) {
    out.message = "no lit frame recorded during the sweep";
    return out;
  }
  if (out.samples.size() >= 3) {
    sigma_mm_ =
        std::clamp(fit.sigma_mm, 0.25 * opt.fast_beam_sigma_mm, 4.0 * opt.fast_beam_sigma_mm);
    peak_tc_ = fit.peak_tc;
  }
  out.found = true;
  out.s_best_mm = rec->s_mm;
  out.tc_best = rec->tc;
  out.record_frame = rec->frame;
  out.peak_mm = fit.mu_mm;
  out.fitted_sigma_mm = fit.sigma_mm;
  return out;
}

std::unique_ptr<MidPlaneSearch> makeSearch(std::string_view name) {
  if (name == "paper") return std::make_unique<PaperSearch>();
  if (name == "fast") return std::make_unique<FastSearch>();
  throw InvalidArgument(fmt::format("unknown search strategy '{}': use 'paper' or 'fast'", name));
}

}  // namespace aecal::collect
