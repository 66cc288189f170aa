// Options that take a positive (or non-negative) number say so when given another: CLI11 2.1.2's
// own checks printed their range as "0.000000 to 1797693134862315708145...000000", a 309-digit
// number (issue 16). The shared check (apps/common/aecal_cli/number_checks.hpp) names the option
// and what it wants. Each run is a parse error, well under 0.1 s.
#include <regex>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "cli_run.hpp"

using namespace aecal_cli_test;

TEST_CASE("a number option out of its range says what it wants, not a 309-digit bound",
          "[cli][numbers]") {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"teach", "--elements", "0", "--robot", "127.0.0.1"},
       "--elements: must be a positive number, got '0'"},
      {{"teach", "--aperture-mm", "-38", "--robot", "127.0.0.1"},
       "--aperture-mm: must be a positive number, got '-38'"},
      {{"teach", "--sampling-rate-mhz", "nan", "--robot", "127.0.0.1"},
       "--sampling-rate-mhz: must be a positive number, got 'nan' (not a finite number)"},
      {{"solve", "d.csv", "--robust-scale", "0"},
       "--robust-scale: must be a positive number, got '0'"},
      {{"solve", "d.csv", "--bootstrap", "-1"},
       "--bootstrap: must be zero or a positive number, got '-1'"},
      {{"simulate", "--protocol", "quick", "--remounts", "-2"},
       "--remounts: must be zero or a positive number, got '-2'"},
      {{"collect", "--sim", "--protocol", "quick", "--sweep-sd-mm", "0"},
       "--sweep-sd-mm: must be a positive number, got '0'"},
  };
  for (const Case& c : cases) {
    const Run r = aecal(c.args);
    INFO(c.args.front() << " " << c.args[1] << ": " << r.err);
    CHECK(r.status == 2);  // a usage error (docs/cli.md "Exit codes")
    CHECK(contains(r.err, c.message));
    CHECK_FALSE(contains(r.err, "not in range"));
    CHECK_FALSE(contains(r.err, "179769313486231570"));
  }
  // In range, the check lets the value through (the command then fails later, for the robot
  // or the data set, not for the number).
  const Run ok = aecal({"solve", "missing.csv", "--robust-scale", "2.5", "--bootstrap", "0"});
  CHECK(ok.status == 1);
  CHECK_FALSE(contains(ok.err, "--robust-scale"));
}

namespace {

/// "N TC reads per mid-plane search" from `aecal collect`'s summary line; -1 if absent.
double readsPerSearch(const std::string& text) {
  std::smatch m;
  static const std::regex re("([0-9.]+) TC reads per mid-plane search");
  return std::regex_search(text, m, re) ? std::stod(m[1]) : -1.0;
}

}  // namespace

TEST_CASE("the fast sweep's goal is set by --sweep-sd-mm, which belongs to the fast search",
          "[cli][numbers][collect]") {
  Scratch dir;
  // The same simulated world (seed 1) with the default goal (0.04 mm) and a smaller one: the
  // sweep's speed goes as the goal squared (docs/collect.md "Search while moving"), (0.04 /
  // 0.025)^2 = 2.6 times slower at 0.025 mm, so a search reads about that many more frames;
  // 1.5 leaves room for the speed's clamps (1-8 mm/s) and the passes a fit takes.
  const Run base = aecal({"collect", "--sim", "--protocol", "quick", "-o",
                          (dir.path / "a" / "result.json").string()});
  const Run fine = aecal({"collect", "--sim", "--protocol", "quick", "--sweep-sd-mm", "0.025",
                          "-o", (dir.path / "b" / "result.json").string()});
  INFO(base.out << base.err << fine.out << fine.err);
  REQUIRE(base.status == 0);
  REQUIRE(fine.status == 0);
  REQUIRE(readsPerSearch(base.out) > 0);
  CHECK(readsPerSearch(fine.out) > 1.5 * readsPerSearch(base.out));
  // The paper's halving steps have no sweep to set, and a goal above the beam's width is not
  // a deviation: both refused before anything runs, naming the option.
  const Run paper = aecal({"collect", "--sim", "--protocol", "quick", "--strategy", "paper",
                           "--sweep-sd-mm", "0.03", "-o", (dir.path / "c" / "result.json").string()});
  CHECK(paper.status == 1);
  CHECK(contains(paper.err, "--sweep-sd-mm belongs to the fast search's sweep"));
  const Run wide = aecal({"collect", "--sim", "--protocol", "quick", "--sweep-sd-mm", "3", "-o",
                          (dir.path / "d" / "result.json").string()});
  CHECK(wide.status == 1);
  CHECK(contains(wide.err, "--sweep-sd-mm 3: give the peak fit's deviation in mm"));
}
