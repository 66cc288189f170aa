#pragma once
// Private to the collection engine (engine.cpp): the learned adjust gap (CollectOptions::
// adaptive_gap, docs/collect.md "The workflow"): how far before the predicted mid-plane each
// search starts, from the beam widths fitted so far and the recent misses of the prediction.

#include <deque>
#include <utility>
#include <vector>

#include "aecal/collect/engine.hpp"

namespace aecal::collect::detail {

class GapModel {
 public:
  /// Beam width fitted at the depth nearest to `depth_mm` (within 5 mm), or 0 if none [mm].
  double sigmaHint(double depth_mm) const;
  /// The adjust gap. Paper: fixed. Fast: start on the near flank of the beam (stop and go:
  /// sqrt(2) sigma before the predicted mid-plane, where a sample tells most about the peak;
  /// `sweeping`: SearchOptions::fast_sweep_flank_sigmas, where the fit's data begins) plus a
  /// margin of adaptive_gap_factor times the largest of the last three misses of the
  /// prediction, clamped to [adaptive_gap_min_mm, adjust_gap_mm] [mm].
  double gap(double depth_mm, const CollectOptions& options, bool sweeping) const;
  /// After a search at `depth_mm`: the miss |found - expected| along the search axis and the
  /// fitted beam width (0: none).
  void learn(double depth_mm, double miss_mm, double fitted_sigma_mm);

 private:
  std::deque<double> misses_mm_;                           ///< the last three misses
  std::vector<std::pair<double, double>> sigma_at_depth_;  ///< fitted (depth, beam sigma) [mm]
};

}  // namespace aecal::collect::detail
