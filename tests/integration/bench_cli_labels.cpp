// What the CLI prints says what it is (issue 16, "Docs that match the program"): the progress
// line marks simulated seconds, evaluate tells files with the same name apart, and --help marks
// --protocol REQUIRED and names what --spacing takes. Each run takes well under 1 s.
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using namespace aecal_cli_test;

TEST_CASE("the progress line of a simulated run marks its times as simulated seconds",
          "[cli][labels]") {
  Scratch dir;
  const Run r = aecal({"collect", "--sim", "--protocol", "quick", "-o",
                       (dir.path / "r.json").string()});
  INFO(r.err);
  REQUIRE(r.status == 0);
  // Off a terminal one line per observation: "obs 14/14 recording  TC ...  elapsed   56.9 s sim
  // ETA    0.0 s sim  corner sigma ..." (docs/collect.md "The progress line").
  CHECK(contains(r.err, "obs 14/14"));
  CHECK(contains(r.err, " s sim  ETA "));
  CHECK(contains(r.err, "ETA    0.0 s sim"));
  CHECK_FALSE(contains(r.err, " s  ETA "));  // the unmarked form of hardware runs
}

TEST_CASE("aecal evaluate labels files with the same name by their directories", "[cli][labels]") {
  Scratch dir;
  for (const char* run : {"run1", "run2"}) {
    const Run c = aecal({"collect", "--sim", "-q", "--protocol", "quick", "--seed",
                         run == std::string("run1") ? "1" : "2", "-o",
                         (dir.path / run / "result.json").string()});
    INFO(c.err);
    REQUIRE(c.status == 0);
  }
  const std::string r1 = (dir.path / "run1" / "result.json").string();
  const std::string r2 = (dir.path / "run2" / "result.json").string();
  const std::string d1 = (dir.path / "run1" / "result.data.csv").string();
  const Run e = aecal({"evaluate", "--calib", r1, r2, d1});
  INFO(e.out << e.err);
  REQUIRE(e.status == 0);
  CHECK(contains(e.out, "\nrun1/result.json "));  // row labels: one directory tells them apart
  CHECK(contains(e.out, "\nrun2/result.json "));
  CHECK(contains(e.out, " result.data.csv\n"));  // a unique name stays a file name
  CHECK_FALSE(contains(e.out, "\nresult.json "));
}

TEST_CASE("aecal --help marks --protocol required and names what --spacing takes", "[cli][labels]") {
  for (const char* command : {"collect", "simulate"}) {
    INFO(command);
    const Run h = aecal({command, "--help"});
    CHECK(h.status == 0);
    CHECK(contains(h.out, "--protocol NAME|FILE"));
    CHECK(contains(h.out, "REQUIRED (unless --"));
  }
  const Run e = aecal({"export", "--help"});
  CHECK(contains(e.out, "--spacing SX[,SZ]"));
  CHECK(contains(e.out, "--image-size W,H"));
  CHECK_FALSE(contains(e.out, "--spacing FLOAT"));
}
