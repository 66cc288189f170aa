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
  SyntheticOptions so;
  so.count = 40;
  so.seed = 41;
  Dataset d = makeSynthetic(so);
  std::mt19937_64 rng(42);
  aecal::test::addImageNoise(d, NoiseSigmas{}, rng);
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
  SyntheticOptions so;
  so.count = 20;
  so.max_angle_rad = 0.0;
  const Dataset d = makeSynthetic(so);
  RansacOptions o;
  o.max_samples = 50;
  const RansacResult r = ransac(d.observations, o);
  CHECK_FALSE(r.found);
  CHECK(r.degenerate_samples == r.samples);
  CHECK(r.summary.termination == "no consensus");
  CHECK(r.rejected.empty());
}

TEST_CASE("RANSAC edge cases: too few observations, bad options", "[ransac][errors]") {
  SyntheticOptions so;
  so.count = 5;
  const Dataset d = makeSynthetic(so);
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
