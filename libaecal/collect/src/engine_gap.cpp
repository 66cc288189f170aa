// The learned adjust gap (engine_gap.hpp).
#include "engine_gap.hpp"

#include <algorithm>
#include <cmath>

namespace aecal::collect::detail {

double GapModel::sigmaHint(double depth_mm) const {
  double best = 0, best_dz = 5.0;
  for (const auto& [z, sigma] : sigma_at_depth_) {
    if (std::abs(z - depth_mm) <= best_dz) {
      best_dz = std::abs(z - depth_mm);
      best = sigma;
    }
  }
  return best;
}

double GapModel::gap(double depth_mm, const CollectOptions& opt, bool sweeping) const {
  if (!opt.adaptive_gap || misses_mm_.empty()) return opt.adjust_gap_mm;
  const double worst = *std::max_element(misses_mm_.begin(), misses_mm_.end());
  const double hint = sigmaHint(depth_mm);
  const double sigma = hint > 0 ? hint : opt.search.fast_beam_sigma_mm;
  const double flank = sweeping ? opt.search.fast_sweep_flank_sigmas : std::sqrt(2.0);
  return std::clamp(flank * sigma + opt.adaptive_gap_factor * worst,
                    opt.adaptive_gap_min_mm, opt.adjust_gap_mm);
}

void GapModel::learn(double depth_mm, double miss_mm, double fitted_sigma_mm) {
  misses_mm_.push_back(miss_mm);
  if (misses_mm_.size() > 3) misses_mm_.pop_front();
  if (fitted_sigma_mm > 0) sigma_at_depth_.emplace_back(depth_mm, fitted_sigma_mm);
}

}  // namespace aecal::collect::detail
