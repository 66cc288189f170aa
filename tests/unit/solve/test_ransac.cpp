// RANSAC over minimal sets of 4: outliers found, degenerate data recognised, determinism.
#include <algorithm>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/core/ransac.hpp"
#include "aecal_test/synthetic.hpp"
#include "helpers.hpp"

using namespace aecal;
using aecal::test::makeSynthetic;
using aecal::test::SyntheticOptions;

TEST_CASE("RANSAC rejects injected outliers and keeps the inliers", "[ransac]") {
  // 40 observations with the default image noise, every 5th (8 of them) moved 2-6 mm.
  // 2 mm is 20 lateral / 40 axial sigmas, far beyond the 4.03-sigma threshold, so every
  // outlier must go. An inlier's whitened norm exceeds 4.03 with probability 1e-3 (chi_3), so
  // among 32 inliers at most one false rejection is tolerated (P(>= 2) < 1e-3).
  std::mt19937_64 rng(42);
  Dataset d = aecal::test::noisySynthetic(40, 41, rng);
  const std::vector<std::size_t> outliers = aecal::test::addOutliers(d, 5, 2.0, 6.0, 43);
  REQUIRE(outliers.size() == 8);

  const RansacResult r = ransac(d.observations);
  INFO(r.summary.message);
  REQUIRE(r.found);
  for (std::size_t i : outliers) {
    CHECK(std::binary_search(r.rejected.begin(), r.rejected.end(), i));
  }
  CHECK(r.rejected.size() <= outliers.size() + 1);
  CHECK(r.inliers.size() + r.rejected.size() == d.observations.size());
  CHECK(r.model.rejected == r.rejected);
  CHECK(r.model.residuals_mm.size() == d.observations.size());
  CHECK(r.summary.solver == "ransac");
  CHECK(r.samples <= RansacOptions{}.max_samples);
  // The model on the inliers is a closed form of 32 good observations: corner error within
  // a few tenths of a mm (the closed form is unweighted; 1 mm is a generous 10x its ~0.1 mm).
  CHECK(aecal::test::maxCornerErrorMm(r.model.tool_T_image, d.truth->tool_T_image) < 1.0);

  // Same seed, same answer.
  const RansacResult again = ransac(d.observations);
  CHECK(again.rejected == r.rejected);
  CHECK(again.samples == r.samples);
}

TEST_CASE("RANSAC on degenerate data finds no consensus", "[ransac]") {
  // Translations only: every minimal sample is rank deficient (observability.hpp).
  const Dataset d = makeSynthetic({.count = 20, .max_angle_rad = 0.0});
  RansacOptions o;
  o.max_samples = 50;
  const RansacResult r = ransac(d.observations, o);
  CHECK_FALSE(r.found);
  CHECK(r.degenerate_samples == r.samples);
  CHECK(r.summary.termination == "no consensus");
  CHECK(r.rejected.empty());
}

TEST_CASE("RANSAC edge cases: too few observations, bad options", "[ransac][errors]") {
  const Dataset d = makeSynthetic({.count = 5});
  const RansacResult r = ransac(d.observations);
  CHECK_FALSE(r.found);
  CHECK(r.summary.termination == "too few observations");
  RansacOptions o;
  o.min_inliers = 4;
  CHECK_THROWS_AS(ransac(d.observations, o), InvalidArgument);
  o = RansacOptions{};
  o.confidence = 1.0;
  CHECK_THROWS_WITH(ransac(d.observations, o), Catch::Contains("confidence"));
}

TEST_CASE("RANSAC threshold from both sides: 3.0 and 3.9 sigma kept, 4.2 and 6 sigma rejected",
          "[ransac][threshold]") {
  // The threshold T = 4.03 is the 99.9 % quantile of chi_3, the whitened residual norm of a
  // true inlier: P(chi_3 > t) = erfc(t / sqrt 2) + sqrt(2 / pi) t exp(-t^2 / 2), so
  //   P(> 3.0) = 2.9e-2, P(> 3.9) = 1.6e-3, P(> 4.03) = 1.0e-3, P(> 4.2) = 5.2e-4.
  // A residual of 3.0 or 3.9 is one that more than one inlier in a thousand reaches: kept.
  // 4.2 and 6.0 are reached by fewer (5.2e-4, 7.5e-8): rejected. So any T outside
  // (3.9, 4.2) fails here. The data are noise-free and one observation is moved laterally by
  // d sigma_lateral: the other observations determine X and P exactly, so that observation's
  // whitened residual is d exactly (no sampling spread: the outcome is deterministic).
  const NoiseSigmas sigma;  // the defaults RansacOptions uses
  for (const auto& [d, rejected] :
       {std::pair{3.0, false}, std::pair{3.9, false}, std::pair{4.2, true}, std::pair{6.0, true}}) {
    Dataset data = makeSynthetic({.count = 30, .seed = 17});
    const std::size_t moved = 11;
    data.observations[moved].p_image.x() += d * sigma.lateral_mm;
    INFO("displacement " << d << " sigma");
    // The exact model sees the moved observation at d sigma.
    CHECK(whitenedResidualNorm(data.observations[moved], data.truth->tool_T_image,
                               data.truth->P_base, sigma) == Approx(d).epsilon(1e-9));
    const RansacResult r = ransac(data.observations);
    INFO(r.summary.message);
    REQUIRE(r.found);
    if (rejected) {
      CHECK(r.rejected == std::vector<std::size_t>{moved});
    } else {
      CHECK(r.rejected.empty());
    }
  }
}

TEST_CASE("RANSAC's elevational allowance keeps an observation that is off the plane by design",
          "[ransac][threshold]") {
  // Noise-free data, one observation 6 elevational sigmas off the plane (1.8 mm): rejected, as
  // above. Allowed 1.8 mm (a tilted observation's directivity shift, docs/solvers.md
  // "Outliers"), its sigma is hypot(0.3, 1.8) = 1.825 mm and its residual 0.99 of it: kept.
  // The same allowance on another observation does not keep it.
  const NoiseSigmas sigma;
  Dataset data = makeSynthetic({.count = 30, .seed = 17});
  const std::size_t moved = 11;
  data.observations[moved].p_image.y() += 6.0 * sigma.elevational_mm;
  RansacOptions o;
  CHECK(ransac(data.observations, o).rejected == std::vector<std::size_t>{moved});
  o.elevational_allowance_mm.assign(data.observations.size(), 0.0);
  o.elevational_allowance_mm[moved] = 1.8;
  const RansacResult kept = ransac(data.observations, o);
  INFO(kept.summary.message);
  REQUIRE(kept.found);
  CHECK(kept.rejected.empty());
  o.elevational_allowance_mm[moved] = 0.0;
  o.elevational_allowance_mm[moved + 1] = 1.8;
  CHECK(ransac(data.observations, o).rejected == std::vector<std::size_t>{moved});
  // One allowance per observation, each a length.
  o.elevational_allowance_mm.pop_back();
  CHECK_THROWS_WITH(ransac(data.observations, o), Catch::Contains("29 entries for 30"));
  o.elevational_allowance_mm.assign(data.observations.size(), -1.0);
  CHECK_THROWS_WITH(ransac(data.observations, o), Catch::Contains(">= 0"));
}
