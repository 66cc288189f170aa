#pragma once
/// \file
/// Mid-plane search along the image y (elevational) axis (paper, "Robot motion's definition",
/// step 1 and the adjust-gap rule). A strategy only decides where to sample; a SearchAxis moves
/// the probe and reads TC. So the same strategy code runs against the robot (through the
/// engine's axis, which moves with Eq. 5 and the current X estimate), the simulator, and a fake
/// beam profile in tests.
///
/// Coordinates: `s` is the image translation along +y from the search start pose [mm]. Moving
/// the image by t = (0, s, 0) (Eq. 5) makes a fixed AE seen at y appear at y - s, so the AE
/// is on the mid-plane at s = y_AE(start). The engine starts every search with the AE
/// expected at positive y (the adjust gap puts it `gap` ahead), so strategies search towards +s.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "aecal/core/dataset.hpp"

namespace aecal::collect {

/// One TC measurement at one probe position.
struct AxisSample {
  double s_mm = 0;  ///< position along the search axis where TC was read (as measured) [mm]
  double tc = 0;    ///< TC, averaged over the reads taken at this position [counts]
  int reads = 1;    ///< number of AE frames averaged
  /// A sweep's frame: the axis's id for it (SearchOutcome::record_frame); -1 for a sample taken
  /// at rest.
  int frame = -1;
};

/// Moves the probe along the search axis and reads TC. Implementations count nothing: the
/// strategy's outcome does. Device faults propagate as aecal::Error exceptions.
class SearchAxis {
 public:
  SearchAxis() = default;
  SearchAxis(const SearchAxis&) = delete;
  SearchAxis& operator=(const SearchAxis&) = delete;
  virtual ~SearchAxis() = default;

  /// Move to `s_mm` (always sends the move) and return the measured position [mm]: the
  /// commanded one, or better the one the robot reports, projected on the axis.
  virtual double moveTo(double s_mm) = 0;
  /// Read `reads` AE frames at the current position; returns the mean TC [counts].
  virtual double readTc(int reads) = 0;
  /// True if sweep() works: the robot can move while the AE board is read.
  virtual bool canSweep() const { return false; }
  /// Move from the current position towards `s_to_mm` at `speed_mm_per_s` (one move, no stop)
  /// reading one AE frame after another; every frame becomes a sample (reads = 1, `frame` set)
  /// at the position measured for that frame's time. After each frame `keep_going` (given the
  /// sweep's samples so far) decides; false stops the arm there. Returns the sweep's samples.
  /// The default throws InvalidArgument (canSweep() is false).
  virtual std::vector<AxisSample> sweep(
      double s_to_mm, double speed_mm_per_s,
      const std::function<bool(const std::vector<AxisSample>&)>& keep_going);
  /// Time between AE frames as measured so far [s] (the default: 1/30 s, docs/simulator.md).
  virtual double framePeriodS() const { return 1.0 / 30.0; }
};

/// Tuning shared by the strategies. Lengths [mm].
struct SearchOptions {
  /// Give up (a resumable "not found" pause) when no TC > 0 was seen within this travel [mm]
  /// (paper: "e.g., 4 cm").
  double limit_mm = 40.0;
  /// Coarse step while TC is still 0 [mm] (paper: "e.g., 2 mm"). Must be smaller than the
  /// visible beam width (about 3.6 mm at the focus with the simulator's defaults).
  double coarse_step_mm = 2.0;
  /// paper: step of the final scan (0.1 mm) and number of TC values it keeps (6).
  double fine_step_mm = 0.1;
  int fine_samples = 6;
  /// paper: halve the step after each back-off until it is at most this, then scan finely.
  double paper_last_halved_step_mm = 0.25;
  /// AE frames averaged per position: paper = 1 (one TC check per step).
  int paper_reads_per_sample = 1;
  /// fast: frames averaged per position. Reads cost one US frame (1/30 s), a move costs its
  /// motion plus the settle time (about 0.4 s), so averaging is the cheap way to lower noise.
  /// 4, not 6: on bench_collect (10 seeds) 4 frames keep the quick protocol's mid-plane
  /// error at 0.059 / 0.260 mm (mean / max, 0.060 / 0.261 with 6) and save 0.37 s per
  /// observation; the error is dominated by the arm's landing (0.1 mm repeatability), not by
  /// the counting noise (sqrt(6/4) = 1.22 times larger per position).
  int fast_reads_per_sample = 4;
  /// fast: prior 1-sigma width of the elevational beam profile [mm] (docs/simulator.md: 0.6 mm at
  /// the focus), used until a fit has measured it.
  double fast_beam_sigma_mm = 0.6;
  /// fast: a better prior for this search (e.g. the width fitted at a similar depth) [mm];
  /// 0 = none.
  double fast_sigma_hint_mm = 0;
  /// fast: accept the probe's position when the refitted peak is within this of it [mm].
  double fast_accept_mm = 0.05;
  /// fast: command the peak again when the arm reports it landed further than this from it
  /// (the UR5's repeatability is 0.1 mm; its reported pose is good to ~0.03 mm) [mm].
  double fast_recommand_mm = 0.05;
  /// fast: at most this many positions after the first lit one (the search stops at the last
  /// fit's peak). 7 costs no accuracy on bench_collect (10 seeds, 4 reads: 0.059 / 0.260 mm
  /// quick, 0.053 / 0.206 mm full against 0.061 / 0.260 and 0.053 / 0.206 with 8).
  int fast_max_samples = 7;
  /// fast: a position whose mean TC is below this is treated as dark [counts]. The board
  /// reports 0 below its threshold (5 counts in the simulator), so the mean over frames of a
  /// faint position is biased high (the frames that fell below the threshold are missing from
  /// the tail, not averaged in): at a true mean of 3 counts the bias in log TC is larger than
  /// the whole slope of the flank. Above twice the threshold a frame falls below it with
  /// probability < 6 % (1.6 sigma of sqrt(10) counting noise) and the bias is negligible.
  double fast_fit_floor_tc = 10.0;
  /// fast: stop reading a position after this many frames if all of them read TC 0 (0: read
  /// fast_reads_per_sample always). A position bright enough for the fit (mean >= 10 counts)
  /// reads 0 in one frame with probability < 4 % (below the threshold 5 by 1.7 sigma of
  /// sqrt(10) counting noise), in two frames < 0.2 %; a dark position needs no more.
  int fast_dark_reads = 2;
  /// fast: search while moving when the axis can (SearchAxis::canSweep): one move through the
  /// beam at a speed that gives the peak fit `fast_sweep_sd_mm` of counting noise, read frame
  /// by frame and stopped once the fit is that confident with both flanks seen; then back
  /// through the beam (at most fast_max_sweeps moves) if it is not. No stop at the mid-plane:
  /// the frame nearest the fitted peak is recorded with its pose moved onto the peak (docs/
  /// collect.md "Search while moving").
  bool fast_sweep = true;
  /// fast sweep: the peak fit's standard deviation from the counting noise that a sweep aims at
  /// and stops at [mm]. The speed follows from the Fisher information of a Gaussian profile
  /// under counting noise, read at frame rate f over the whole beam: var(mu) = v sigma /
  /// (f sqrt(2 pi) A), so v = f sqrt(2 pi) A sd^2 / sigma (A the peak TC, sigma the width).
  double fast_sweep_sd_mm = 0.04;
  /// fast sweep: how far from the fitted peak, in beam widths, a sweep starts (the engine's
  /// adjust gap) and ends [sigma]. The fit keeps TC >= fast_fit_floor_tc (10 counts), which at
  /// a peak of 100-240 counts lies 2.1-2.5 sigma out; a sample's information about the peak
  /// grows as u^2 exp(-u^2 / 2) (u in widths), largest at sqrt(2) and still 0.58 of that at 2.2.
  /// Starting and stopping at 1.5 sigma instead left the fit with 1.6 times the variance the
  /// sweep's speed was planned for (bench_collect, 50 seeds; docs/collect.md).
  double fast_sweep_flank_sigmas = 2.2;
  double fast_sweep_min_speed_mm_per_s = 1.0;  ///< fast sweep: slowest sweep [mm/s]
  double fast_sweep_max_speed_mm_per_s = 8.0;  ///< fast sweep: fastest sweep [mm/s]
  /// fast sweep: peak TC assumed before a fit has measured one [counts] (low: a slow sweep).
  double fast_prior_peak_tc = 60.0;
  int fast_max_sweeps = 4;  ///< fast sweep: at most this many moves through the beam
  /// Where the engine expects the peak (its adjust gap) [mm]; 0 = unknown. A sweep starts out
  /// towards expected + 3 sigma + 1 mm rather than the limit.
  double expected_peak_mm = 0;
};

/// What a search found and what it cost.
struct SearchOutcome {
  bool found = false;
  double s_best_mm = 0;        ///< where the probe was left (the mid-plane estimate) [mm]
  double tc_best = 0;          ///< TC there (or the best seen) [counts]
  int moves = 0;               ///< moves commanded along the axis
  int reads = 0;               ///< AE frames read
  double fitted_sigma_mm = 0;  ///< fast: fitted beam sigma [mm]; 0 if not fitted
  /// fast: the fitted peak (the mid-plane) [mm]; the engine records the pose moved along y by
  /// peak_mm - s_best_mm (at most a few tenths of a mm). Unset: the probe's position is it.
  std::optional<double> peak_mm;
  /// fast sweep: the frame (AxisSample::frame) to record, taken at s_best_mm while moving; -1:
  /// record at the probe's final position.
  int record_frame = -1;
  std::vector<AxisSample> samples;  ///< in the order taken
  std::string message;              ///< when !found: what happened and what to do
};

/// A mid-plane search strategy. Leaves the probe at s_best_mm when found.
class MidPlaneSearch {
 public:
  virtual ~MidPlaneSearch() = default;
  virtual std::string name() const = 0;
  virtual SearchOutcome search(SearchAxis& axis, const SearchOptions& options) = 0;
  /// True if search() with `options` on an axis whose canSweep() is `axis_can_sweep` starts
  /// with a sweep: its first readings are taken while the arm moves, so the move before it
  /// needs no settle (the engine's blended approach, docs/collect.md). Default: false.
  virtual bool sweepsFirst(const SearchOptions& options, bool axis_can_sweep) const {
    (void)options;
    (void)axis_can_sweep;
    return false;
  }
};

/// The paper's search: steps of `coarse_step_mm` while TC rises; when it falls, move back by
/// twice the step and halve it; when the step is at most `paper_last_halved_step_mm`, scan
/// `fine_samples` positions `fine_step_mm` apart and move to the one with the largest TC.
class PaperSearch final : public MidPlaneSearch {
 public:
  std::string name() const override { return "paper"; }
  SearchOutcome search(SearchAxis& axis, const SearchOptions& options) override;
};

/// The default search. The elevational beam profile is Gaussian, TC(s) = A exp(-(s - mu)^2 /
/// (2 sigma^2)), so log TC is a parabola and three lit positions determine the peak exactly;
/// the positions that say most about mu are the flanks at |s - mu| = sqrt(2) sigma (they
/// maximise (s - mu)^2 TC(s), the Fisher information on mu under counting noise).
///  1. Coarse steps (coarse_step_mm) until TC > 0 (the engine starts on the near flank).
///  2. Jump to the far flank predicted from the first TC with the remembered peak height A and
///     width sigma; fit with the width fixed (2 positions) -> mu.
///  3. Move to mu, read, fit all three parameters (weighted least squares on log TC, weight =
///     TC x reads = the inverse variance of log TC); repeat until the refitted peak is within
///     fast_accept_mm of the probe.
///  4. If the arm reports it landed further than fast_recommand_mm from the peak, command the
///     peak again.
/// Each position averages fast_reads_per_sample frames (4): a frame costs 1/30 s, a move about
/// 0.45 s (motion + settle), so averaging is the cheap way to beat the counting noise.
/// Remembers the fitted sigma and A for the next search.
class FastSearch final : public MidPlaneSearch {
 public:
  std::string name() const override { return "fast"; }
  SearchOutcome search(SearchAxis& axis, const SearchOptions& options) override;
  /// fast_sweep on an axis that can sweep.
  bool sweepsFirst(const SearchOptions& options, bool axis_can_sweep) const override {
    return options.fast_sweep && axis_can_sweep;
  }
  /// The search while moving (SearchOptions::fast_sweep); search() uses it when the axis can.
  SearchOutcome sweepSearch(SearchAxis& axis, const SearchOptions& options);
  /// Beam width remembered from the last fit [mm] (0 before the first).
  double beamSigmaMm() const { return sigma_mm_; }
  /// Peak TC remembered from the last fit [counts] (0 before the first).
  double peakTc() const { return peak_tc_; }

 private:
  double sigma_mm_ = 0;
  double peak_tc_ = 0;
};

/// Fit of a Gaussian to (s, TC) samples with TC > 0 by weighted least squares on log TC; samples
/// at the counter's ceiling (counterCeilingTc, core/directivity.hpp) are left out.
struct GaussianFit {
  bool ok = false;      ///< false with fewer than 2 lit samples or a non-negative curvature
  double mu_mm = 0;     ///< peak position [mm]
  double sigma_mm = 0;  ///< 1-sigma width [mm]
  double peak_tc = 0;   ///< A [counts]
  /// Standard deviation of mu_mm from the weights' counting-noise model (inverse variance of
  /// log TC = TC x reads), scaled up by the fit's reduced chi-square when that exceeds 1 [mm].
  double mu_sd_mm = 0;
};

/// log TC = a + b s + c s^2 with c < 0: mu = -b / (2c), sigma = sqrt(-1 / (2c)). With exactly
/// two lit samples the width is taken as `sigma_prior_mm` (then only a and b are fitted).
GaussianFit fitGaussian(const std::vector<AxisSample>& samples, double sigma_prior_mm);

/// "paper" or "fast"; throws InvalidArgument naming the value and the choices otherwise.
std::unique_ptr<MidPlaneSearch> makeSearch(std::string_view name);

}  // namespace aecal::collect
