// Observability verdicts: each degenerate data set named by its cause, with the null-space
// dimension the algebra predicts; good data observable.
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/core/observability.hpp"
#include "aecal_test/synthetic.hpp"

namespace {

using aecal::Observation;

// Exactly consistent observations for the given image orientations (as rotation vectors
// applied to the nominal "z down" orientation) and AE image points.
std::vector<Observation> makeData(const std::vector<Eigen::Vector3d>& rotations,
                                  const std::vector<Eigen::Vector3d>& points) {
  const Eigen::Isometry3d X = aecal::test::syntheticTrueX();
  const Eigen::Vector3d P = aecal::test::syntheticTrueP();
  Eigen::Matrix3d R0;
  R0 << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  std::vector<Observation> out;
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    Eigen::Isometry3d base_T_image = Eigen::Isometry3d::Identity();
    base_T_image.linear() = R0 * aecal::test::axisAngle(rotations[i]);
    base_T_image.translation() = P - base_T_image.linear() * points[i];
    Observation o;
    o.base_T_tool = base_T_image * X.inverse();
    o.p_image = points[i];
    out.push_back(o);
  }
  return out;
}

struct Draw {
  std::mt19937_64 rng{77};
  std::uniform_real_distribution<double> u{-1.0, 1.0};
  double operator()() { return u(rng); }
  Eigen::Vector3d rotation(double max_rad) {
    return max_rad * Eigen::Vector3d((*this)(), (*this)(), (*this)());
  }
  Eigen::Vector3d point() { return {15.0 * (*this)(), 0.0, 22.5 + 12.5 * (*this)()}; }
};

// Singular values below sqrt(eps) * s_max are exact zeros seen through the normal equations
// (see ObservabilityOptions); 1e-6 sits between that (1.5e-8) and the smallest value of any
// non-degenerate set here (> 1e-3).
int nullDimension(const aecal::Observability& ob) {
  int n = 0;
  for (double s : ob.singular_values) n += (s < 1e-6 * ob.singular_values.front()) ? 1 : 0;
  return n;
}

std::vector<Observation> build(int n, const std::function<Eigen::Vector3d(Draw&)>& rotation,
                               const std::function<Eigen::Vector3d(Draw&)>& point) {
  Draw draw;
  std::vector<Eigen::Vector3d> rs, ps;
  for (int i = 0; i < n; ++i) {
    rs.push_back(rotation(draw));
    ps.push_back(point(draw));
  }
  return makeData(rs, ps);
}

constexpr double kMaxRad = 0.5236;  // +-30 deg, the paper's protocols

}  // namespace

TEST_CASE("well-spread data are observable, with the numbers", "[observability]") {
  const auto data = build(
      30, [](Draw& d) { return d.rotation(kMaxRad); }, [](Draw& d) { return d.point(); });
  const auto ob = aecal::assessObservability(data);
  CHECK(ob.observable);
  CHECK(ob.verdict == "observable");
  REQUIRE(ob.singular_values.size() == 12);
  for (std::size_t j = 1; j < 12; ++j) CHECK(ob.singular_values[j] <= ob.singular_values[j - 1]);
  // The same division of the same two doubles: bit for bit.
  CHECK(ob.condition_number == ob.singular_values.front() / ob.singular_values.back());
  CHECK(ob.threshold == aecal::ObservabilityOptions{}.min_relative_singular_value);
  CHECK(1.0 / ob.condition_number > ob.threshold);
  CHECK(nullDimension(ob) == 0);
  CHECK_THAT(ob.message, Catch::Contains("condition number"));
  // Column scaling makes the singular values independent of units: the same data in
  // pixels of 0.1 mm give the same values, to rounding. sigma_j = sqrt(lambda_j) of the
  // column-scaled 12x12 normal matrix M = D N D (observability.hpp, ScaledNormal). The x10
  // rounds each design entry once and each entry of N is a sum over the 3 x 30 = 90 rows, so
  // the scaled M differs by at most ~90 eps |M|; the symmetric eigensolver's backward error
  // adds ~12 eps |M| (n = 12). Weyl: |d lambda_j| <= 102 eps lambda_max, so
  // |d sigma_j| <= 102 eps lambda_max / (2 sigma_j) = 51 eps sigma_max^2 / sigma_j.
  auto px = data;
  for (auto& o : px) o.p_image *= 10.0;
  const auto ob_px = aecal::assessObservability(px, true);
  const double s_max = ob.singular_values.front();
  for (std::size_t j = 0; j < 12; ++j) {
    const double tol =
        51 * std::numeric_limits<double>::epsilon() * s_max * s_max / ob.singular_values[j];
    CHECK(ob_px.singular_values[j] == Approx(ob.singular_values[j]).margin(tol));
  }
  CHECK_THAT(ob_px.message, Catch::Contains("scale"));
}

TEST_CASE("fewer than 4 observations: too few", "[observability]") {
  for (int n = 0; n < 4; ++n) {
    const auto data = build(
        n, [](Draw& d) { return d.rotation(kMaxRad); }, [](Draw& d) { return d.point(); });
    const auto ob = aecal::assessObservability(data);
    INFO("n = " << n);
    CHECK_FALSE(ob.observable);
    CHECK(ob.verdict == "too few observations");
    CHECK_THAT(ob.message, Catch::Contains(std::to_string(n) + " given"));
  }
  // Exactly 4 general observations are enough (12 equations, 12 unknowns).
  const auto four = build(
      4, [](Draw& d) { return d.rotation(kMaxRad); }, [](Draw& d) { return d.point(); });
  CHECK(aecal::assessObservability(four).observable);
}

TEST_CASE("translations only: t_X and P inseparable (3-dim null space)", "[observability]") {
  const auto data = build(
      20, [](Draw&) { return Eigen::Vector3d(0.1, -0.2, 0.3); }, [](Draw& d) { return d.point(); });
  const auto ob = aecal::assessObservability(data);
  CHECK_FALSE(ob.observable);
  CHECK(ob.verdict == "translations only");
  CHECK(nullDimension(ob) == 3);
  CHECK_THAT(ob.message, Catch::Contains("threshold"));

  // With robot orientation noise of 1e-5 rad the design is no longer exactly singular but
  // still far below the threshold (sigma_rel ~ 0.27 x 1e-5).
  auto noisy = data;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  for (auto& o : noisy) {
    o.base_T_tool.linear() =
        o.base_T_tool.linear() *
        aecal::test::axisAngle(1e-5 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng)));
  }
  const auto ob_noisy = aecal::assessObservability(noisy);
  CHECK_FALSE(ob_noisy.observable);
  CHECK(ob_noisy.verdict == "translations only");
}

TEST_CASE("rotations about one axis only: translation along the axis lost (1-dim null)",
          "[observability]") {
  for (int axis = 0; axis < 3; ++axis) {
    const auto data = build(
        20,
        [axis](Draw& d) { return Eigen::Vector3d(kMaxRad * d() * Eigen::Vector3d::Unit(axis)); },
        [](Draw& d) { return d.point(); });
    const auto ob = aecal::assessObservability(data);
    INFO("axis " << axis);
    CHECK_FALSE(ob.observable);
    CHECK(ob.verdict == "rotations about one axis only");
    CHECK(nullDimension(ob) == 1);
  }
}

TEST_CASE("AE points at one depth, on one line, at one position", "[observability]") {
  auto general_rotation = [](Draw& d) { return d.rotation(kMaxRad); };
  SECTION("one depth: c3 and t_X enter only as z0 c3 + t_X (3-dim null)") {
    const auto ob = aecal::assessObservability(
        build(20, general_rotation, [](Draw& d) { return Eigen::Vector3d(15.0 * d(), 0, 20.0); }));
    CHECK_FALSE(ob.observable);
    CHECK(ob.verdict == "AE points at one depth");
    CHECK(nullDimension(ob) == 3);
  }
  SECTION("one slanted line x = 0.5 z - 10 (3-dim null)") {
    const auto ob = aecal::assessObservability(build(20, general_rotation, [](Draw& d) {
      const double z = 22.5 + 12.5 * d();
      return Eigen::Vector3d(0.5 * z - 10.0, 0, z);
    }));
    CHECK_FALSE(ob.observable);
    CHECK(ob.verdict == "AE points on one line");
    CHECK(nullDimension(ob) == 3);
  }
  SECTION("one image position: only X p0 is seen (6-dim null)") {
    const auto ob = aecal::assessObservability(
        build(20, general_rotation, [](Draw&) { return Eigen::Vector3d(3.0, 0, 25.0); }));
    CHECK_FALSE(ob.observable);
    CHECK(ob.verdict == "AE at one image position");
    CHECK(nullDimension(ob) == 6);
  }
}

TEST_CASE("the relative threshold is an option", "[observability]") {
  // Rotations of +-1 deg: sigma_rel ~ 5e-3 (ObservabilityOptions comment): observable by
  // default (1e-4), not with a strict 1e-2.
  const auto data = build(
      30, [](Draw& d) { return d.rotation(0.0175); }, [](Draw& d) { return d.point(); });
  CHECK(aecal::assessObservability(data).observable);
  aecal::ObservabilityOptions strict;
  strict.min_relative_singular_value = 1e-2;
  const auto ob = aecal::assessObservability(data, false, strict);
  CHECK_FALSE(ob.observable);
  CHECK(ob.threshold == 1e-2);
  // None of the structural causes applies (1 deg > 0.2 deg, points spread): said so.
  CHECK(ob.verdict == "ill-conditioned");
}
