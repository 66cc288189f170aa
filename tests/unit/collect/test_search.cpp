// Mid-plane search strategies on a fake beam profile whose peak is known exactly.
#include <algorithm>
#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include "aecal/collect/search.hpp"
#include "aecal/core/directivity.hpp"
#include "aecal/core/error.hpp"

using namespace aecal::collect;

namespace {

/// TC(s) = A exp(-(s - mu)^2 / (2 sigma^2)), optionally with counting noise
/// round(mean + sqrt(mean) N(0,1)) and a threshold below which TC reads 0 (as docs/simulator.md's
/// board).
class BeamAxis final : public SearchAxis {
 public:
  BeamAxis(double mu, double sigma, double peak, bool noisy, std::uint64_t seed = 1,
           double threshold = 5.0)
      : mu_(mu), sigma_(sigma), peak_(peak), noisy_(noisy), threshold_(threshold), rng_(seed) {}
  double moveTo(double s_mm) override {
    s_ = s_mm;
    ++moves;
    max_travel = std::max(max_travel, std::abs(s_mm));
    return s_mm;
  }
  double readTc(int reads) override {
    double sum = 0;
    for (int k = 0; k < reads; ++k) {
      const double mean = peak_ * std::exp(-(s_ - mu_) * (s_ - mu_) / (2 * sigma_ * sigma_));
      double tc = noisy_ ? std::round(mean + std::sqrt(mean) * n01_(rng_)) : mean;
      if (tc < threshold_) tc = 0;
      sum += tc;
    }
    ++read_calls;
    return sum / reads;
  }
  double position() const { return s_; }
  int moves = 0, read_calls = 0;
  double max_travel = 0;

 private:
  double mu_, sigma_, peak_;
  bool noisy_;
  double threshold_;
  double s_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
};

}  // namespace

TEST_CASE("fitGaussian recovers an exact Gaussian from three samples", "[collect][search]") {
  const double mu = 3.7, sigma = 0.8, A = 90;
  std::vector<AxisSample> s;
  for (double x : {2.5, 3.1, 4.6})
    s.push_back({x, A * std::exp(-(x - mu) * (x - mu) / (2 * sigma * sigma)), 1});
  const GaussianFit f = fitGaussian(s, 0.6);
  REQUIRE(f.ok);
  // Exact data, 3 equations in 3 unknowns: only rounding error remains.
  CHECK(f.mu_mm == Approx(mu).margin(1e-9));
  CHECK(f.sigma_mm == Approx(sigma).margin(1e-9));
  CHECK(f.peak_tc == Approx(A).epsilon(1e-9));
}

TEST_CASE("fitGaussian with two samples uses the width prior", "[collect][search]") {
  const double mu = 1.0, sigma = 0.7;
  std::vector<AxisSample> s;
  for (double x : {0.2, 1.9})
    s.push_back({x, 50 * std::exp(-(x - mu) * (x - mu) / (2 * sigma * sigma)), 2});
  const GaussianFit f = fitGaussian(s, sigma);  // the true width as prior: exact
  REQUIRE(f.ok);
  CHECK(f.mu_mm == Approx(mu).margin(1e-9));
  // Dark samples and a single lit one cannot be fitted.
  CHECK_FALSE(fitGaussian({{0.0, 0.0, 1}, {1.0, 10.0, 1}}, 0.6).ok);
  // Increasing log TC with positive curvature has no peak.
  CHECK_FALSE(fitGaussian({{0, 1, 1}, {1, 2, 1}, {2, 8, 1}}, 0.6).ok);
}

TEST_CASE("fitGaussian leaves out a counter saturated at the beam top", "[collect][search]") {
  // A beam of peak 400 counts read by a counter that stops at 255 (the simulator's
  // ae.tc_saturation, docs/simulator.md): 7 samples read 255, and the sweep stopped 1.5 widths
  // past the peak, so the flat top would pull a fit of every sample towards the near side.
  // Below the ceiling the samples are exact: the fit is exact to rounding.
  const double mu = 2.0, sigma = 0.8, A = 400, ceiling = 255;
  std::vector<AxisSample> s;
  int at_ceiling = 0;
  for (double x = mu - 2.5 * sigma; x <= mu + 1.5 * sigma; x += 0.2) {
    const double tc = std::min(ceiling, A * std::exp(-(x - mu) * (x - mu) / (2 * sigma * sigma)));
    at_ceiling += tc == ceiling ? 1 : 0;
    s.push_back({x, tc, 1});
  }
  REQUIRE(at_ceiling >= 3);
  const GaussianFit f = fitGaussian(s, 0.6);
  REQUIRE(f.ok);
  CHECK(f.mu_mm == Approx(mu).margin(1e-9));
  CHECK(f.sigma_mm == Approx(sigma).margin(1e-9));
  CHECK(f.peak_tc == Approx(A).epsilon(1e-9));
  // The rule: the largest value read at least 3 times; twice is counting noise's coincidence.
  CHECK(aecal::counterCeilingTc({12, 255, 255, 255, 40}) == 255);
  CHECK(std::isinf(aecal::counterCeilingTc({12, 250, 250, 40})));
  CHECK(std::isinf(aecal::counterCeilingTc({})));
}

TEST_CASE("both strategies find the exact peak of a noise-free beam", "[collect][search]") {
  SearchOptions opt;
  for (double mu : {0.3, 2.9, 5.0, 11.35, 37.0}) {
    for (double sigma : {0.6, 1.2}) {
      INFO("mu " << mu << " sigma " << sigma);
      {
        BeamAxis axis(mu, sigma, 120, false);
        PaperSearch paper;
        const SearchOutcome o = paper.search(axis, opt);
        REQUIRE(o.found);
        // The final scan is a 0.1 mm grid around the peak: its best point is within half a
        // step of the true peak of a unimodal profile.
        CHECK(std::abs(axis.position() - mu) <= 0.5 * opt.fine_step_mm + 1e-9);
        CHECK(o.s_best_mm == Approx(axis.position()));
      }
      {
        BeamAxis axis(mu, sigma, 120, false);
        FastSearch fast;
        const SearchOutcome o = fast.search(axis, opt);
        REQUIRE(o.found);
        // Noise-free Gaussian: the log-parabola fit is exact, so the probe ends on the peak
        // up to the acceptance tolerance.
        CHECK(std::abs(axis.position() - mu) <= opt.fast_accept_mm + 1e-9);
        CHECK(o.fitted_sigma_mm == Approx(sigma).epsilon(1e-6));
      }
    }
  }
}

TEST_CASE("fast search with counting noise stays within 4 Cramer-Rao sigmas", "[collect][search]") {
  // Each position averages n = fast_reads_per_sample frames with Poisson-like noise. Two
  // flank samples at |s - mu| = sqrt(2) sigma carry Fisher information 2 * 2 * A e^-1 * n /
  // sigma^2 on mu (d log TC / d mu = (s - mu) / sigma^2, var(log TC) = 1 / (n TC)); the peak
  // sample adds none, so std(mu) >= sigma / sqrt(4 n A / e). The flanks are placed with the prior
  // width (0.6 mm against a true 0.6..1.3 mm), which costs up to a factor ~1.25 in std; 4 of those
  // inflated sigmas, 5 CRB, bound a single trial's error (exceeded with probability ~6e-5 per
  // trial, ~0.01 over the 150 trials).
  SearchOptions opt;
  std::mt19937_64 rng(20260314);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  double worst_ratio = 0;
  int total_moves = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const double mu = 1.0 + 6.0 * u01(rng), sigma = 0.6 + 0.7 * u01(rng), A = 60 + 60 * u01(rng);
    BeamAxis axis(mu, sigma, A, true, 1000 + static_cast<std::uint64_t>(trial));
    FastSearch fast;
    const SearchOutcome o = fast.search(axis, opt);
    REQUIRE(o.found);
    const double crb = sigma / std::sqrt(4.0 * opt.fast_reads_per_sample * A / std::exp(1.0));
    worst_ratio = std::max(worst_ratio, std::abs(axis.position() - mu) / crb);
    total_moves += o.moves;
  }
  CHECK(worst_ratio <= 5.0);
  INFO("mean moves " << total_moves / 150.0);
  // From 1..7 mm ahead with 2 mm coarse steps the strategy needs at most 4 coarse moves, then
  // the far flank, the peak and maybe a second flank/peak/re-command: 9 bounds the mean.
  CHECK(total_moves / 150.0 <= 9.0);
}

TEST_CASE("fast search beats the paper's in moves on the same noisy beam", "[collect][search]") {
  SearchOptions opt;
  int paper_moves = 0, fast_moves = 0;
  for (int trial = 0; trial < 20; ++trial) {
    BeamAxis a(5.0 + 0.1 * trial, 0.6, 120, true, 7 + static_cast<std::uint64_t>(trial));
    BeamAxis b(5.0 + 0.1 * trial, 0.6, 120, true, 7 + static_cast<std::uint64_t>(trial));
    PaperSearch paper;
    FastSearch fast;
    REQUIRE(paper.search(a, opt).found);
    REQUIRE(fast.search(b, opt).found);
    paper_moves += a.moves;
    fast_moves += b.moves;
  }
  // The paper's halving schedule needs >= 4 coarse + 4 halvings + 6 fine = 14 moves at least.
  CHECK(paper_moves >= 14 * 20);
  CHECK(fast_moves * 2 < paper_moves);
}

TEST_CASE("no AE within the limit: a not-found outcome that says what to do", "[collect][search]") {
  SearchOptions opt;
  opt.limit_mm = 40;
  for (const std::string name : {"paper", "fast"}) {
    INFO(name);
    BeamAxis axis(60.0, 0.6, 120, false);  // beyond the limit
    const auto search = makeSearch(name);
    const SearchOutcome o = search->search(axis, opt);
    CHECK_FALSE(o.found);
    CHECK(axis.max_travel <= opt.limit_mm + 1e-9);
    CHECK(o.message.find("not found within 40.0 mm") != std::string::npos);
    CHECK(o.message.find("sensitivity") != std::string::npos);
  }
  CHECK_THROWS_AS(makeSearch("gauss"), aecal::InvalidArgument);
  SearchOptions bad;
  bad.coarse_step_mm = 0;
  BeamAxis axis(3.0, 0.6, 120, false);
  PaperSearch paper;
  CHECK_THROWS_AS(paper.search(axis, bad), aecal::InvalidArgument);
}

TEST_CASE("fast search: a too-wide width prior and faint flanks do not pull the fit away",
          "[collect][search][regression]") {
  // Regression for bench_collect's 2.1 mm outlier (full protocol, seed 4, rot_x-15_p3, before
  // the fit floor): the first lit position was near the peak (TC 106), the width remembered
  // from another depth was 1.26 mm against a true 0.7, so the far-flank jump (sqrt(2) * 1.26 mm)
  // came out dark and the look-back position was faint (mean TC 3 over 6 frames, most of them
  // below the threshold of 5). Fitted with the prior width, that censored mean pulled the peak
  // 2 mm away; the search walked into the dark and stopped on the flank. Positions below
  // fast_fit_floor_tc are now dark for the fit.
  SearchOptions opt;
  opt.fast_sigma_hint_mm = 1.26;
  const double sigma = 0.7, A = 110;
  // Cramer-Rao bound of the two-flank design (see above): sigma / sqrt(24 A / e) = 0.022 mm.
  // Flanks placed with a prior 1.8x too wide land at ~2.5 true sigmas (dark) before the search
  // adapts, which leaves the final fit with flanks at 0.7-1.4 sigma: Fisher information down
  // by up to ~2, std up by sqrt(2). 4 of those sigmas: 5.7 CRB, 0.13 mm.
  const double bound = 4.0 * std::sqrt(2.0) * sigma / std::sqrt(24.0 * A / std::exp(1.0));
  double worst = 0;
  for (int trial = 0; trial < 60; ++trial) {
    // The coarse grid (0, 2, 4, ...) meets the beam at every phase: mu = 4.0 .. 6.0 mm.
    const double mu = 4.0 + trial / 30.0;
    BeamAxis axis(mu, sigma, A, true, 4000 + static_cast<std::uint64_t>(trial));
    FastSearch fast;
    const SearchOutcome o = fast.search(axis, opt);
    INFO("trial " << trial << " mu " << mu);
    REQUIRE(o.found);
    worst = std::max(worst, std::abs(axis.position() - mu));
  }
  CHECK(worst <= bound);
}

TEST_CASE("the Gaussian fit's peak deviation matches the spread of the peak under counting noise",
          "[collect][search]") {
  // 400 noisy profiles (TC = mean + sqrt(mean) N(0,1), the simulator's counting noise at
  // scale 1, docs/simulator.md), 25 frames across +-2.5 sigma. The fit's mu_sd_mm predicts the
  // spread of mu; the spread of 400 draws is known to 1/sqrt(2 * 400) = 3.5 % (1 sigma), so
  // the two agree within 4 of those (14 %) plus 6 % for the log-linearised weights at A = 200.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double A = 200.0, sigma = 0.8, mu = 0.3;
  std::vector<double> mus;
  double predicted = 0;
  const int trials = 400;
  for (int t = 0; t < trials; ++t) {
    std::vector<AxisSample> v;
    for (int k = 0; k < 25; ++k) {
      const double s = mu - 2.5 * sigma + 5.0 * sigma * k / 24.0;
      const double mean = A * std::exp(-0.5 * (s - mu) * (s - mu) / (sigma * sigma));
      const double tc = std::max(0.0, std::round(mean + std::sqrt(mean) * n01(rng)));
      if (tc >= 10) v.push_back(AxisSample{s, tc, 1, -1});
    }
    const GaussianFit f = fitGaussian(v, sigma);
    REQUIRE(f.ok);
    mus.push_back(f.mu_mm);
    predicted += f.mu_sd_mm / trials;
  }
  double mean = 0, var = 0;
  for (double m : mus) mean += m / trials;
  for (double m : mus) var += (m - mean) * (m - mean) / (trials - 1);
  const double spread = std::sqrt(var);
  CHECK(std::abs(mean - mu) < 4.0 * spread / std::sqrt(trials));  // unbiased within 4 SE
  CHECK(predicted == Approx(spread).epsilon(0.20));
}

namespace {

/// A beam profile the probe sweeps through: frames 1/30 s apart, the probe moving at the
/// commanded speed (no ramps), TC with the counting noise and threshold of BeamAxis.
class SweepAxis final : public SearchAxis {
 public:
  SweepAxis(double mu, double sigma, double peak, std::uint64_t seed)
      : mu_(mu), sigma_(sigma), peak_(peak), rng_(seed) {}
  double moveTo(double s_mm) override {
    s_ = s_mm;
    return s_;
  }
  double readTc(int) override { return frameTc(); }
  bool canSweep() const override { return true; }
  std::vector<AxisSample> sweep(
      double s_to_mm, double speed_mm_per_s,
      const std::function<bool(const std::vector<AxisSample>&)>& keep_going) override {
    ++sweeps;
    std::vector<AxisSample> out;
    const double step = speed_mm_per_s / 30.0;
    const double dir = s_to_mm > s_ ? 1.0 : -1.0;
    for (;;) {
      const bool moving = std::abs(s_to_mm - s_) > 1e-12;
      s_ = moving ? (std::abs(s_to_mm - s_) <= step ? s_to_mm : s_ + dir * step) : s_;
      out.push_back(AxisSample{s_, frameTc(), 1, frames++});
      if (!moving || !keep_going(out)) break;
    }
    return out;
  }
  int sweeps = 0, frames = 0;

 private:
  double frameTc() {
    const double mean = peak_ * std::exp(-(s_ - mu_) * (s_ - mu_) / (2 * sigma_ * sigma_));
    const double tc = std::round(mean + std::sqrt(mean) * n01_(rng_));
    return tc < 5.0 ? 0.0 : tc;
  }
  double mu_, sigma_, peak_;
  double s_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
};

}  // namespace

TEST_CASE("the sweep finds the peak to its goal unbiased, records a frame beside it, stops early",
          "[collect][search]") {
  // 200 searches, the peak 1.5 mm ahead (the engine's gap), sigma 0.8 mm, A = 100 counts, the
  // width and height known from an earlier search (as the engine passes them on).
  const double sigma = 0.8, A = 100, mu = 1.5;
  SearchOptions opt;
  opt.expected_peak_mm = mu;
  opt.fast_sigma_hint_mm = sigma;
  std::vector<double> err;
  int frames = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    FastSearch search;
    SweepAxis axis(mu, sigma, A, seed);
    const SearchOutcome out = search.search(axis, opt);
    REQUIRE(out.found);
    REQUIRE(out.peak_mm.has_value());
    REQUIRE(out.record_frame >= 0);
    err.push_back(*out.peak_mm - mu);
    // The recorded frame is the one nearest the fitted peak: within half a frame's travel
    // (8 mm/s at most / 30 Hz / 2 = 0.13 mm) plus the fit's own scatter around the frame grid.
    CHECK(std::abs(out.s_best_mm - *out.peak_mm) <= 0.14);
    frames += axis.frames;
  }
  double mean = 0, var = 0;
  const double n = static_cast<double>(err.size());
  for (double e : err) mean += e / n;
  for (double e : err) var += (e - mean) * (e - mean) / (n - 1);
  const double sd = std::sqrt(var);
  // Unbiased: the mean within 4 standard errors of 0.
  CHECK(std::abs(mean) < 4.0 * sd / std::sqrt(200.0));
  // The speed aims at fast_sweep_sd_mm (0.04 mm); a first pass is kept up to 1.5 times it and a
  // second pass is added otherwise, so the spread lies between about 0.5 and 1.5 times the
  // goal; the 200-draw estimate of sd is good to 5 % (1 sigma).
  CHECK(sd < 1.5 * opt.fast_sweep_sd_mm);
  CHECK(sd > 0.3 * opt.fast_sweep_sd_mm);
  // Stops once confident: far fewer frames than a sweep to the 40 mm limit (40 mm at the
  // slowest 1 mm/s = 1200 frames; a pass through the beam takes well under 100).
  CHECK(frames / 200.0 < 100.0);
}

TEST_CASE("paper search: tied TC counts on a flat beam top go to their middle, not the first",
          "[collect][search]") {
  // The board reports whole counts, so near the peak of a wide, dim beam (sigma 1.35 mm at
  // 35 mm depth, 60 counts) TC rounds to the same value over +-0.17 mm: 3-4 of the final
  // scan's 0.1 mm positions tie. Taking the first tied one stops short of the peak by about
  // half the tied run (~0.1 mm) on every search, the same sign every time: a shared error.
  // Noise-free, over 40 peak positions spread uniformly over 1 mm, the remaining error is the
  // 0.1 mm grid's (uniform, sd 0.029 mm per search), so the mean over 40 has sd 0.0046 mm:
  // 5 sd = 0.023 mm is the tolerance (the first-tied rule is ~4x that off).
  class Rounded final : public SearchAxis {
   public:
    explicit Rounded(double mu) : mu_(mu) {}
    double moveTo(double s_mm) override { return s_ = s_mm; }
    double readTc(int) override {
      return std::round(60.0 * std::exp(-(s_ - mu_) * (s_ - mu_) / (2 * 1.35 * 1.35)));
    }
    double s_ = 0;

   private:
    double mu_;
  };
  double sum = 0;
  const int n = 40;
  for (int k = 0; k < n; ++k) {
    const double mu = 6.0 + (k + 0.5) / n;
    Rounded axis(mu);
    PaperSearch paper;
    const SearchOutcome o = paper.search(axis, SearchOptions{});
    REQUIRE(o.found);
    CHECK(axis.s_ == Approx(o.s_best_mm));  // the probe is left where it says
    // The profile ends where the search stopped (docs/collect.md).
    CHECK(o.samples.back().s_mm == Approx(o.s_best_mm));
    sum += o.s_best_mm - mu;
  }
  CHECK(std::abs(sum / n) < 0.023);
}
