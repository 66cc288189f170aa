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

#include <memory>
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
  int fast_reads_per_sample = 6;
  /// fast: prior 1-sigma width of the elevational beam profile [mm] (refined from each fit).
  double fast_beam_sigma_mm = 0.6;
  /// fast: stop refining when the fitted peak moves by less than this [mm].
  double fast_tolerance_mm = 0.03;
  /// fast: at most this many samples after the first lit one.
  int fast_max_samples = 8;
};

/// What a search found and what it cost.
struct SearchOutcome {
  bool found = false;
  double s_best_mm = 0;             ///< where the probe was left (the mid-plane estimate) [mm]
  double tc_best = 0;               ///< TC there (or the best seen) [counts]
  int moves = 0;                    ///< moves commanded along the axis
  int reads = 0;                    ///< AE frames read
  double fitted_sigma_mm = 0;       ///< fast: fitted beam sigma [mm]; 0 if not fitted
  std::vector<AxisSample> samples;  ///< in the order taken
  std::string message;              ///< when !found: what happened and what to do
};

/// A mid-plane search strategy. Leaves the probe at s_best_mm when found.
class MidPlaneSearch {
 public:
  virtual ~MidPlaneSearch() = default;
  virtual std::string name() const = 0;
  virtual SearchOutcome search(SearchAxis& axis, const SearchOptions& options) = 0;
};

/// The paper's search: steps of `coarse_step_mm` while TC rises; when it falls, move back by
/// twice the step and halve it; when the step is at most `paper_last_halved_step_mm`, scan
/// `fine_samples` positions `fine_step_mm` apart and move to the one with the largest TC.
class PaperSearch final : public MidPlaneSearch {
 public:
  std::string name() const override { return "paper"; }
  SearchOutcome search(SearchAxis& axis, const SearchOptions& options) override;
};

/// The default search: coarse steps until TC > 0, then a Gaussian beam model
/// TC(s) = A exp(-(s - mu)^2 / (2 sigma^2)) fitted to log TC (weighted least squares,
/// weight = TC x reads, the inverse variance of log TC for counting noise) over a few averaged
/// samples; jump to the fitted peak, read there, refit, and stop when mu moves by less than
/// `fast_tolerance_mm`. Remembers the fitted sigma for the next search.
class FastSearch final : public MidPlaneSearch {
 public:
  std::string name() const override { return "fast"; }
  SearchOutcome search(SearchAxis& axis, const SearchOptions& options) override;
  /// Current beam-width prior [mm] (0 = use SearchOptions::fast_beam_sigma_mm).
  double beamSigmaMm() const { return sigma_mm_; }

 private:
  double sigma_mm_ = 0;
};

/// Fit of a Gaussian to (s, TC) samples with TC > 0 by weighted least squares on log TC.
struct GaussianFit {
  bool ok = false;      ///< false with fewer than 2 lit samples or a non-negative curvature
  double mu_mm = 0;     ///< peak position [mm]
  double sigma_mm = 0;  ///< 1-sigma width [mm]
  double peak_tc = 0;   ///< A [counts]
};

/// log TC = a + b s + c s^2 with c < 0: mu = -b / (2c), sigma = sqrt(-1 / (2c)). With exactly
/// two lit samples the width is taken as `sigma_prior_mm` (then only a and b are fitted).
GaussianFit fitGaussian(const std::vector<AxisSample>& samples, double sigma_prior_mm);

/// "paper" or "fast"; throws InvalidArgument naming the value and the choices otherwise.
std::unique_ptr<MidPlaneSearch> makeSearch(std::string_view name);

}  // namespace aecal::collect
