// Result JSON: exact round trip, schema, extra keys, and validation errors naming the JSON
// pointer (and, for files, the line) of the bad field.
#include <cmath>
#include <limits>
#include <sstream>

#include <catch2/catch.hpp>

#include "aecal/core/gate.hpp"
#include "aecal/io/result_io.hpp"
#include "aecal_test/synthetic.hpp"
#include "io_test_util.hpp"

using namespace aecal;
using nlohmann::json;
using test::catchParseError;
using test::sameBits;
namespace fs = std::filesystem;

namespace {

CalibrationResult fullResult() {
  CalibrationResult r;
  r.tool_T_image = test::syntheticTrueX();
  r.P_base = test::syntheticTrueP() + Eigen::Vector3d(0.1, 1.0 / 3.0, -0.0);
  r.scale = Eigen::Vector2d(0.296, 0.0385);
  r.scale_estimated = true;
  Eigen::Matrix<double, 6, 6> A;
  for (int i = 0; i < 36; ++i) A(i / 6, i % 6) = std::sin(1.0 + i);
  r.covariance_X = A * A.transpose() * 1e-3;
  r.covariance_P = Eigen::Matrix3d::Identity() * 0.04 + Eigen::Matrix3d::Constant(1e-3);
  r.corner_sigma_mm = Eigen::Vector4d(0.31, 0.29, 0.45, 0.52);
  r.observability.observable = true;
  r.observability.verdict = "observable";
  r.observability.singular_values = {12.5, 3.25, 1e-3, 0.0};
  r.observability.condition_number = std::numeric_limits<double>::infinity();
  r.observability.threshold = 1e-4;
  r.observability.message = "smallest/largest singular value 0 < threshold 1e-4";
  r.summary = {"auto", true, 7, 120.5, 1.0 / 7.0, "converged", "ceres: cost [mm^2]", 0.0123, {}};
  r.summary.cost_history = {120.5, 3.0, 1.0 / 7.0, std::numeric_limits<double>::quiet_NaN()};
  SolverSummary cf{"closed-form", true, 1, 0, 3.5, "converged", "linear", 1e-4, {}};
  r.stages = {cf, r.summary};
  r.residuals_mm = {0.1, 0.25, 7.5, 0.3};
  r.rejected = {2};
  r.input_sha256 = "d.csv:abc, d.meta.json:def";
  r.warnings = {"d.csv: 1 recorded rotation was not orthonormal within 1e-06"};
  r.gate.max_corner_sigma_mm = 0.6;
  // Its covariance's rotation sigma is at most sqrt(trace) <= sqrt(18e-3) rad = 7.7 deg: within
  // half of this bound, so the corners alone decide the verdict below.
  r.gate.max_rotation_sigma_deg = 60.0 + 1.0 / 3.0;
  r.gate.max_scale_ratio = 12.0;
  DirectivityModel d;
  d.a = 1.0 / 0.7;
  d.a_sigma = 1.0 / 30.0;
  d.profiles = 40;
  d.base_R_axis_image = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, -2, 0.5).normalized()).matrix();
  r.directivity = d;
  return r;
}

void requireSame(const CalibrationResult& a, const CalibrationResult& b) {
  for (int i = 0; i < 16; ++i) {
    REQUIRE(sameBits(a.tool_T_image.matrix()(i / 4, i % 4), b.tool_T_image.matrix()(i / 4, i % 4)));
  }
  for (int i = 0; i < 3; ++i) REQUIRE(sameBits(a.P_base(i), b.P_base(i)));
  REQUIRE(sameBits(a.scale(0), b.scale(0)));
  REQUIRE(sameBits(a.scale(1), b.scale(1)));
  REQUIRE(a.scale_estimated == b.scale_estimated);
  REQUIRE(a.covariance_X.has_value() == b.covariance_X.has_value());
  if (a.covariance_X) REQUIRE(*a.covariance_X == *b.covariance_X);
  REQUIRE(a.covariance_P.has_value() == b.covariance_P.has_value());
  if (a.covariance_P) REQUIRE(*a.covariance_P == *b.covariance_P);
  REQUIRE(a.corner_sigma_mm.has_value() == b.corner_sigma_mm.has_value());
  if (a.corner_sigma_mm) REQUIRE(*a.corner_sigma_mm == *b.corner_sigma_mm);
  REQUIRE(a.observability.observable == b.observability.observable);
  REQUIRE(a.observability.verdict == b.observability.verdict);
  REQUIRE(a.observability.singular_values == b.observability.singular_values);
  REQUIRE(sameBits(a.observability.condition_number, b.observability.condition_number));
  REQUIRE(sameBits(a.observability.threshold, b.observability.threshold));
  REQUIRE(a.observability.message == b.observability.message);
  const auto same_summary = [](const SolverSummary& x, const SolverSummary& y) {
    REQUIRE(x.solver == y.solver);
    REQUIRE(x.converged == y.converged);
    REQUIRE(x.iterations == y.iterations);
    REQUIRE(sameBits(x.initial_cost, y.initial_cost));
    REQUIRE(sameBits(x.final_cost, y.final_cost));
    REQUIRE(x.termination == y.termination);
    REQUIRE(x.message == y.message);
    REQUIRE(sameBits(x.wall_time_s, y.wall_time_s));
    REQUIRE(x.cost_history.size() == y.cost_history.size());
    for (std::size_t k = 0; k < x.cost_history.size(); ++k) {
      if (std::isnan(x.cost_history[k])) {
        REQUIRE(std::isnan(y.cost_history[k]));
      } else {
        REQUIRE(sameBits(x.cost_history[k], y.cost_history[k]));
      }
    }
  };
  same_summary(a.summary, b.summary);
  REQUIRE(a.stages.size() == b.stages.size());
  for (std::size_t k = 0; k < a.stages.size(); ++k) same_summary(a.stages[k], b.stages[k]);
  REQUIRE(a.residuals_mm == b.residuals_mm);
  REQUIRE(a.rejected == b.rejected);
  REQUIRE(a.input_sha256 == b.input_sha256);
  REQUIRE(a.warnings == b.warnings);
  REQUIRE(sameBits(a.gate.max_corner_sigma_mm, b.gate.max_corner_sigma_mm));
  REQUIRE(sameBits(a.gate.max_rotation_sigma_deg, b.gate.max_rotation_sigma_deg));
  REQUIRE(sameBits(a.gate.max_scale_ratio, b.gate.max_scale_ratio));
  REQUIRE(a.directivity.has_value() == b.directivity.has_value());
  if (a.directivity) {
    REQUIRE(sameBits(a.directivity->a, b.directivity->a));
    REQUIRE(sameBits(a.directivity->a_sigma, b.directivity->a_sigma));
    REQUIRE(a.directivity->profiles == b.directivity->profiles);
    REQUIRE(a.directivity->base_R_axis_image == b.directivity->base_R_axis_image);
  }
}

/// The 1-based line `n` of `text`.
std::string lineOf(const std::string& text, std::size_t n) {
  std::istringstream in(text);
  std::string line;
  for (std::size_t k = 0; k < n && std::getline(in, line); ++k) {
  }
  return line;
}

}  // namespace

TEST_CASE("result: round trip through a file is exact", "[io][result]") {
  test::ScratchDir dir("result");
  const CalibrationResult r = fullResult();
  io::writeResult(r, dir / "r.json");
  requireSame(r, io::readResult(dir / "r.json"));
  requireSame(r, io::resultFromJson(io::resultToJson(r), "memory"));
  // Absent optionals stay absent.
  CalibrationResult minimal;
  io::writeResult(minimal, dir / "m.json");
  requireSame(minimal, io::readResult(dir / "m.json"));
}

TEST_CASE("result: schema for humans", "[io][result]") {
  CalibrationResult r;
  // 90 degrees about z: q = (cos 45, 0, 0, sin 45); stored with w >= 0 even if Eigen's
  // conversion returned the other sign.
  r.tool_T_image.linear() << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  r.tool_T_image.translation() = Eigen::Vector3d(4, -7.5, 102);
  const json j = io::resultToJson(r);
  CHECK(j.at("format") == "aecal-result");
  CHECK(j.at("version") == 1);
  const double h = std::sqrt(0.5);
  const auto q = j.at("tool_T_image").at("quaternion_wxyz").get<std::vector<double>>();
  // Tolerance: the quaternion is computed from the matrix with a square root and a division,
  // a few ulp of 1.
  CHECK(q[0] == Approx(h).margin(4e-16));
  CHECK(q[1] == Approx(0).margin(4e-16));
  CHECK(q[2] == Approx(0).margin(4e-16));
  CHECK(q[3] == Approx(h).margin(4e-16));
  CHECK(j.at("tool_T_image").at("translation_mm") == json({4.0, -7.5, 102.0}));
  CHECK(j.at("tool_T_image").at("matrix").at(0) == json({0.0, -1.0, 0.0, 4.0}));
  CHECK(j.at("tool_T_image").at("matrix").at(3) == json({0.0, 0.0, 0.0, 1.0}));
  CHECK(j.at("covariance_X").is_null());

  CalibrationResult flipped = r;  // a rotation whose quaternion Eigen may return with w < 0
  flipped.tool_T_image.linear() =
      Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  CHECK(io::resultToJson(flipped).at("tool_T_image").at("quaternion_wxyz").at(0).get<double>() >=
        0);

  CalibrationResult inf;
  inf.observability.condition_number = std::numeric_limits<double>::infinity();
  CHECK(io::resultToJson(inf).at("observability").at("condition_number") == "Infinity");
}

TEST_CASE("result: the gate's verdict is written for scripts and computed again when read",
          "[io][result]") {
  CalibrationResult r = fullResult();  // worst corner 0.52 mm against the bound 0.6: amber
  json j = io::resultToJson(r);
  CHECK(j.at("gate").at("verdict") == "marginal");
  CHECK(j.at("gate").at("worst_corner_sigma_mm") == 0.52);
  CHECK(j.at("gate").at("max_corner_sigma_mm") == 0.6);
  r.gate.max_corner_sigma_mm = 0.5;
  CHECK(io::resultToJson(r).at("gate").at("verdict") == "not usable");
  // A hand-edited verdict does not make a result usable: the reader keeps only the bounds.
  j["gate"]["verdict"] = "usable";
  j["gate"]["max_corner_sigma_mm"] = 0.5;
  const CalibrationResult back = io::resultFromJson(j, "memory");
  CHECK(back.gate.max_corner_sigma_mm == 0.5);
  CHECK_FALSE(aecal::applyGate(back).usable());
  // A file from before the gate is judged by the default bounds.
  j.erase("gate");
  CHECK(io::resultFromJson(j, "memory").gate.max_corner_sigma_mm ==
        aecal::GateCriteria{}.max_corner_sigma_mm);
}

TEST_CASE("result: nothing is written that would not read back", "[io][result]") {
  test::ScratchDir dir("result_bounds");
  CalibrationResult r = fullResult();
  // A diverged solve: X 1e9 mm away, beyond the reader's 1e6 mm bound on lengths.
  r.tool_T_image.translation().x() = 1e9;
  const fs::path out = dir / "r.json";
  CHECK_THROWS_WITH(io::writeResult(r, out),
                    Catch::Contains("refusing to write") && Catch::Contains("would not read back") &&
                        Catch::Contains("translation"));
  CHECK_FALSE(fs::exists(out));
  r = fullResult();
  io::writeResult(r, out);  // the same result within the bounds is written
  CHECK(fs::exists(out));
}

TEST_CASE("result: extra keys are merged and ignored when read", "[io][result]") {
  test::ScratchDir dir("extra");
  const CalibrationResult r = fullResult();
  const json extra = {{"truth_errors", {{"rotation_deg", 0.01}}}, {"provenance", "aecal solve"}};
  io::writeResult(r, dir / "r.json", extra);
  const json j = json::parse(test::readFile(dir / "r.json"));
  CHECK(j.at("truth_errors").at("rotation_deg") == 0.01);
  CHECK(j.at("provenance") == "aecal solve");
  requireSame(r, io::readResult(dir / "r.json"));
  CHECK_THROWS_AS(io::writeResult(r, dir / "x.json", {{"summary", 1}}), InvalidArgument);
  CHECK_THROWS_AS(io::writeResult(r, dir / "x.json", json::array({1})), InvalidArgument);
  CHECK(!std::filesystem::exists(dir / "x.json"));
}

TEST_CASE("result: validation errors name the JSON pointer and the line", "[io][result]") {
  test::ScratchDir dir("result_err");
  const json good = io::resultToJson(fullResult());
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    std::string pointer;
    std::string message;
    std::string key_on_line;  ///< the error's line must contain this (empty: skip)
  };
  const std::vector<Case> cases = {
      {"not orthonormal", [](json& j) { j["tool_T_image"]["matrix"][0][0] = 0.5; },
       "/tool_T_image/matrix", "orthonormal", "\"matrix\""},
      {"quaternion disagrees",
       [](json& j) {
         j["tool_T_image"]["quaternion_wxyz"] = {1, 0, 0, 0};
       },
       "/tool_T_image/quaternion_wxyz", "disagrees", "\"quaternion_wxyz\""},
      {"quaternion not unit",
       [](json& j) {
         j["tool_T_image"]["quaternion_wxyz"] = {2, 0, 0, 0};
       },
       "/tool_T_image/quaternion_wxyz", "norm", "\"quaternion_wxyz\""},
      {"translation disagrees", [](json& j) { j["tool_T_image"]["translation_mm"][2] = 0; },
       "/tool_T_image/translation_mm", "disagrees", "\"translation_mm\""},
      {"missing P", [](json& j) { j.erase("P_base_mm"); }, "/P_base_mm", "missing", ""},
      {"bad type", [](json& j) { j["summary"]["converged"] = "yes"; }, "/summary/converged",
       "true or false", "\"converged\""},
      {"stage type", [](json& j) { j["stages"][1]["iterations"] = 1.5; }, "/stages/1/iterations",
       "integer", "\"iterations\""},
      {"rejected out of range", [](json& j) { j["rejected"] = {9}; }, "/rejected/0", "out of range",
       ""},
      {"unknown key in X",
       [](json& j) {
         j["tool_T_image"]["quaternion"] = {1, 0, 0, 0};
       },
       "/tool_T_image/quaternion", "unknown key", "\"quaternion\""},
      {"asymmetric covariance", [](json& j) { j["covariance_P_mm2"][0][1] = 5.0; },
       "/covariance_P_mm2", "symmetric", "\"covariance_P_mm2\""},
      {"negative scale", [](json& j) { j["scale_xz"][1] = -1.0; }, "/scale_xz/1", "positive", ""},
      {"newer version", [](json& j) { j["version"] = 2; }, "/version", "not supported",
       "\"version\""},
      {"wrong format", [](json& j) { j["format"] = "aecal-dataset"; }, "/format",
       "\"aecal-result\"", "\"format\""},
      {"gate bound not positive", [](json& j) { j["gate"]["max_corner_sigma_mm"] = 0; }, "/gate",
       "max_corner_sigma_mm", ""},
      {"unknown gate key", [](json& j) { j["gate"]["max_sigma"] = 1; }, "/gate/max_sigma",
       "unknown key", "\"max_sigma\""},
      {"negative directivity curvature",
       [](json& j) { j["directivity_correction"]["a_per_rad2"] = -1.0; },
       "/directivity_correction/a_per_rad2", ">= 0", "\"a_per_rad2\""},
      {"directivity reference not a rotation",
       [](json& j) { j["directivity_correction"]["base_R_axis_image"][0][0] = 2.0; },
       "/directivity_correction/base_R_axis_image", "orthonormal", ""},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    json j = good;
    c.edit(j);
    const std::string text = j.dump(2);
    test::writeFile(dir / "r.json", text);
    const ParseError e = catchParseError([&] { (void)io::readResult(dir / "r.json"); });
    INFO(e.what());
    const std::string what = e.what();
    CHECK(what.find("at " + c.pointer + ":") != std::string::npos);
    CHECK(what.find(c.message) != std::string::npos);
    CHECK(e.file() == (dir / "r.json").string());
    CHECK(e.line() > 0);
    if (!c.key_on_line.empty())
      CHECK(lineOf(text, e.line()).find(c.key_on_line) != std::string::npos);
    // The in-memory parser reports the same pointer, without a line.
    const ParseError m = catchParseError([&] { (void)io::resultFromJson(j, "memory"); });
    CHECK(std::string(m.what()).find("memory: at " + c.pointer + ":") == 0);
  }
}
