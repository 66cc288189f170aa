// The quality gate through the real binary (docs/solvers.md "The quality gate"): a weak
// collection (six small rotations) is solved, but `solve` and `collect` leave with exit 5 and
// say why before X, `export` refuses it without --force, and the report's banner is red. A
// tracker-style data set whose rotations are rounded to ~1e-3 solves, with a warning.
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using aecal_cli_test::contains;
using aecal_cli_test::Scratch;
using aecal_cli_test::slurp;

namespace {

/// `aecal ARGS...`, stdout and stderr together (the verdict goes to stdout, refusals to stderr).
struct Ran {
  int status = -1;
  std::string out;
};
Ran aecal(const std::vector<std::string>& args) {
  const aecal_cli_test::Run r = aecal_cli_test::aecal(args);
  return {r.status, r.out + r.err};
}

/// Rewrites the CSV data set `path` in place: every field of a column for which `edit(name,
/// value)` returns a value gets it (std::nullopt keeps the field).
template <class Edit>
void editColumns(const std::string& path, Edit edit) {
  std::istringstream in(slurp(path));
  std::string line;
  std::getline(in, line);
  std::string text = line + "\n";
  std::vector<std::string> header;
  {
    std::stringstream h(line);
    for (std::string f; std::getline(h, f, ',');) header.push_back(f);
  }
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string out;
    std::size_t k = 0;
    for (std::string f; std::getline(row, f, ','); ++k) {
      if (const std::optional<std::string> v = edit(header.at(k), f)) f = *v;
      out += (k ? "," : "") + f;
    }
    text += out + "\n";
  }
  std::ofstream(path) << text;
}

/// Six targets 2 deg off the start about each axis: the data determine X, but loosely.
void writeWeakProtocol(const fs::path& p) {
  nlohmann::json targets = nlohmann::json::array();
  const char* names[] = {"x", "y", "z"};
  for (int axis = 0; axis < 3; ++axis) {
    for (const double deg : {-2.0, 2.0}) {
      std::vector<double> r(3, 0.0);
      r[static_cast<std::size_t>(axis)] = deg;
      targets.push_back({{"rotation_deg", r},
                         {"ae_xz_mm", {deg < 0 ? -5.0 : 5.0, 25.0}},
                         {"label", std::string("rot_") + names[axis] + (deg < 0 ? "-2" : "+2")}});
    }
  }
  std::ofstream(p) << nlohmann::json{
      {"name", "weak"},
      {"description", "six small rotations"},
      {"targets",
       targets}}.dump(2);
}

}  // namespace

TEST_CASE("gate: aecal solve of a weak collection exits 5 and export refuses it") {
  Scratch d;
  writeWeakProtocol(d.path / "weak.json");
  const std::string data = (d.path / "weak.csv").string();
  REQUIRE(aecal({"simulate", "--protocol", (d.path / "weak.json").string(), "-o", data}).status ==
          0);
  const std::string result = (d.path / "weak.result.json").string();
  const Ran solved = aecal({"solve", data, "-o", result});
  INFO(solved.out);
  CHECK(solved.status == 5);
  // The verdict comes before X, and names the bound.
  const std::size_t verdict = solved.out.find("verdict: NOT USABLE: worst corner sigma");
  CHECK(verdict != std::string::npos);
  CHECK(verdict < solved.out.find("X = tool_T_image"));
  CHECK(contains(solved.out, "is above the bound 0.8 mm (--max-corner-sigma)"));
  const nlohmann::json j = nlohmann::json::parse(slurp(result));
  CHECK(j.at("gate").at("verdict") == "not usable");
  CHECK(j.at("gate").at("worst_corner_sigma_mm").get<double>() > 0.8);

  const fs::path tfm = d.path / "x.tfm";
  const Ran refused = aecal({"export", result, "--format", "tfm", "-o", tfm.string()});
  INFO(refused.out);
  CHECK(refused.status == 5);
  CHECK(contains(refused.out, "calibrated but not usable"));
  CHECK_FALSE(fs::exists(tfm));
  const Ran forced = aecal({"export", result, "--format", "tfm", "--force", "-o", tfm.string()});
  CHECK(forced.status == 0);
  CHECK(fs::exists(tfm));

  const fs::path html = d.path / "r.html";
  REQUIRE(aecal({"report", result, data, "-o", html.string()}).status == 0);
  CHECK(
      contains(slurp(html), "<p class=\"verdict bad\" id=\"gate\">NOT USABLE: worst corner sigma"));
}

TEST_CASE("gate: the same weak data pass when the bound is loosened on the command line") {
  Scratch d;
  writeWeakProtocol(d.path / "weak.json");
  const std::string data = (d.path / "weak.csv").string();
  REQUIRE(aecal({"simulate", "--protocol", (d.path / "weak.json").string(), "-o", data}).status ==
          0);
  // Bounds far above anything six observations give: the gate alone changed the exit code.
  const Ran loose =
      aecal({"solve", data, "--max-corner-sigma", "1e5", "--max-rotation-sigma", "179"});
  INFO(loose.out);
  CHECK(loose.status == 0);
  CHECK(contains(loose.out, "verdict: Usable"));
}

TEST_CASE("gate: aecal collect of a weak protocol writes the result and exits 5") {
  Scratch d;
  writeWeakProtocol(d.path / "weak.json");
  const fs::path result = d.path / "run" / "result.json";
  const Ran run = aecal({"collect", "--sim", "--protocol", (d.path / "weak.json").string(),
                         "--quiet", "-o", result.string()});
  INFO(run.out);
  CHECK(run.status == 5);
  CHECK(contains(run.out, "verdict: NOT USABLE"));
  CHECK(contains(run.out, "not usable: "));
  REQUIRE(fs::exists(result));
  CHECK(nlohmann::json::parse(slurp(result)).at("gate").at("verdict") == "not usable");
}

TEST_CASE("gate: rotations rounded like a tracker's export solve, with a warning") {
  Scratch d;
  const std::string data = (d.path / "full.csv").string();
  REQUIRE(aecal({"simulate", "--protocol", "full", "--seed", "3", "-o", data}).status == 0);
  // Round every rotation entry to 3 decimals, as an optical tracker's export might: |R^T R - I|
  // then reaches ~1e-3, beyond the 1e-6 of an exact rotation and within the 1e-2 projected.
  editColumns(data,
              [](const std::string& name, const std::string& v) -> std::optional<std::string> {
                if (name.size() != 3 || name[0] != 'r' ||
                    !std::isdigit(static_cast<unsigned char>(name[1])))
                  return std::nullopt;
                char b[32];
                std::snprintf(b, sizeof b, "%.3f", std::stod(v));
                return std::string(b);
              });
  const Ran solved = aecal({"solve", data});
  INFO(solved.out);
  CHECK(solved.status == 0);
  CHECK(contains(solved.out, "warning: "));
  CHECK(contains(solved.out, "recorded rotations were not orthonormal within 1e-06"));
  CHECK(contains(solved.out, "verdict: Usable, with care"));
}

TEST_CASE("gate: a poor data set is said to be poor first, and exits 5") {
  Scratch d;
  const std::string data = (d.path / "poor.csv").string();
  REQUIRE(aecal({"simulate", "--protocol", "full", "--seed", "5", "-o", data}).status == 0);
  // 5 mm of noise on every image point: ~50-100x the stated AE sigmas (0.1 / 0.05 mm lateral /
  // axial), far beyond the 10x that --max-noise-ratio allows (docs/solvers.md).
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 5.0);
  editColumns(data,
              [&](const std::string& name, const std::string& v) -> std::optional<std::string> {
                if (name != "p_x_mm" && name != "p_z_mm") return std::nullopt;
                return std::to_string(std::stod(v) + noise(rng));
              });
  const Ran solved = aecal({"solve", data});
  INFO(solved.out);
  CHECK(solved.status == 5);
  const std::size_t verdict =
      solved.out.find("verdict: NOT USABLE: the residuals say the image noise is ");
  CHECK(verdict != std::string::npos);
  CHECK(verdict < solved.out.find("X = tool_T_image"));
  CHECK(contains(solved.out, "x the stated sigmas"));
  CHECK(contains(solved.out, "bound 10x, --max-noise-ratio"));
}
