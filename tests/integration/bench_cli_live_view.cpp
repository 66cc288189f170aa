// `aecal collect --igtl-port` through the real binary: --pace holds a simulated run back to its
// simulated time over the speed-up (docs/user-guide.md "Live view in 3D Slicer"), and the
// live-view options are checked before anything runs. What the server sends is tested against
// an OpenIGTLink client in tests/unit/igtl.
#include <chrono>
#include <regex>
#include <string>

#include <catch2/catch.hpp>

#include "cli_run.hpp"

using namespace aecal_cli_test;

#ifdef AECAL_TEST_HAVE_IGTL

TEST_CASE("aecal collect --pace N runs a simulated collection at N x real time", "[cli][igtl]") {
  Scratch dir;
  constexpr double kSpeed = 60.0;  // the quick protocol's ~1 simulated minute in ~1 s
  const auto t0 = std::chrono::steady_clock::now();
  const Run r = aecal({"collect", "--sim", "-q", "--protocol", "quick", "--igtl-port", "0",
                       "--pace", "60", "-o", (dir.path / "r.json").string()});
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO(r.out << r.err);
  REQUIRE(r.status == 0);
  // "collection: 14 observations, 56.9 s simulated (...)": the run's simulated time.
  std::smatch m;
  REQUIRE(std::regex_search(r.out, m, std::regex(R"(observations, ([0-9.]+) s simulated)")));
  const double sim_s = std::stod(m[1]);
  INFO("simulated " << sim_s << " s, wall " << wall_s << " s");
  REQUIRE(sim_s > 10.0);
  // The pacer sleeps until wall >= simulated / speed at every AE reading and move; the last
  // ones come within the final search, and the printed time is at most one rounding (0.05 s)
  // above the true one: so wall >= (sim - 0.05 - the time after the last paced call) / speed.
  // The engine's only unpaced waits are settle times of a few frames (< 1 simulated s).
  CHECK(wall_s >= (sim_s - 1.05) / kSpeed);
}

TEST_CASE("aecal collect refuses --pace and --igtl-rate values it cannot use", "[cli][igtl]") {
  Scratch dir;
  const std::string out = (dir.path / "r.json").string();
  const auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args{"collect", "--sim", "-q", "--protocol", "quick", "-o", out};
    args.insert(args.end(), extra.begin(), extra.end());
    return aecal(args);
  };
  const Run no_view = run({"--pace", "10"});
  CHECK(no_view.status == 1);
  CHECK(contains(no_view.err, "--pace slows a simulated run down for the live view"));
  const Run bad = run({"--pace", "fast", "--igtl-port", "0"});
  CHECK(bad.status == 1);
  CHECK(contains(bad.err, "--pace 'fast': give real (real time) or N > 0"));
  const Run zero = run({"--pace", "0", "--igtl-port", "0"});
  CHECK(zero.status == 1);
  CHECK(contains(zero.err, "--pace '0'"));
  const Run rate = run({"--igtl-rate", "0", "--igtl-port", "0"});
  CHECK(rate.status == 1);
  CHECK(contains(rate.err, "--igtl-rate 0: give the most messages per second per device"));
  const Run help = aecal({"collect", "--help"});
  CHECK(contains(help.out, "--igtl-rate HZ=30"));
  CHECK(contains(help.out, "--pace real|N"));
}

#endif
