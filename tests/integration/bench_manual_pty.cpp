// `aecal collect --manual --sim` driven through a pseudo-terminal like a user at the keyboard:
// jog keys to find the AE's plane (watching the TC meter on the screen), Enter to record at a
// few orientations, u to undo one, q to finish; the result and the journal must hold the
// observations recorded minus the one undone.

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <thread>

#include "aecal/collect/journal.hpp"
#include "aecal/io/result_io.hpp"
#include "bench_child.hpp"

using namespace aecal;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

/// TC on the last meter line drawn ("TC   87 [..."), -1 for "TC   --" or none yet.
int lastTc(const std::string& screen) {
  const auto at = screen.rfind("TC ");
  if (at == std::string::npos) return -1;
  const char* p = screen.c_str() + at + 3;
  char* end = nullptr;
  const long v = std::strtol(p, &end, 10);
  return end == p ? -1 : static_cast<int>(v);
}

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

/// A key, then time for the session to handle it and redraw (20 Hz loop; generous for a
/// loaded machine).
void press(test::Child& c, char key) {
  c.write(std::string(1, key));
  c.waitFor("\x1b[K", 2s);  // the redraw (or event line) that follows every key
  c.waitFor("@@never@@", 150ms);
}

/// Jog along image y until the meter shows TC > 0: the beam is ~1-3 mm wide (2.5 sigma of
/// 0.6-1.6 mm), so 1 mm steps cannot jump over it.
bool seekPlane(test::Child& c) {
  if (lastTc(c.output()) > 0) return true;
  for (const char key : std::string("YYYYYY") + std::string(12, 'y')) {
    press(c, key);
    if (lastTc(c.output()) > 0) return true;
  }
  return false;
}

/// From the taught O: find the plane and record, then bigger steps (8 mm, 16 deg) and, for
/// each key of `keys` (rotations about the AE, translations), the key and a record after
/// re-finding the plane (the taught X's error tilts it away). Stops once `enough` observations
/// are recorded; returns how many were.
int recordAlong(test::Child& c, const std::string& keys, int enough) {
  // The simulated user taught O with the AE a few mm ahead along +y: find the plane first.
  for (int k = 0; k < 40 && lastTc(c.output()) <= 0; ++k) press(c, 'Y');
  REQUIRE(lastTc(c.output()) > 0);
  press(c, '\r');
  press(c, '+');
  press(c, '+');
  press(c, '+');
  for (const char key : keys) {
    if (count(c.output(), "recorded observation ") >= enough) break;
    press(c, key);
    if (seekPlane(c)) press(c, '\r');
  }
  return count(c.output(), "recorded observation ");
}

}  // namespace

TEST_CASE("aecal collect --manual on the simulator, scripted through a pseudo-terminal") {
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() / ("aecal_manual_pty_" + std::to_string(rd()));
  fs::create_directories(dir);
  const fs::path result = dir / "result.json";
  test::Child c({AECAL_EXE, "collect", "--manual", "--sim", "-o", result.string()}, true);
  INFO(c.output());
  REQUIRE(c.waitFor("manual mode: Enter record", 30s));
  REQUIRE(c.waitFor("recorded 0", 30s));

  press(c, '1');  // not a key of manual mode: ignored, the meter is redrawn
  const int recorded = recordAlong(c, "KkkJjjIiiX", 1000);
  const int refused = count(c.output(), "not recorded");
  INFO("recorded " << recorded << ", refused " << refused);
  REQUIRE(recorded >= 6);
  press(c, 'u');
  REQUIRE(c.waitFor("withdrew observation", 5s));
  c.write("q");
  const std::optional<int> status = c.wait(60s);
  // A handful of hand-guided poses: whether they calibrate well enough is the quality gate's
  // call (docs/solvers.md), and the exit status must say what the result's verdict says.
  REQUIRE(status.has_value());
  REQUIRE((*status == 0 || *status == 5));
  CHECK(c.output().find("wrote " + result.string()) != std::string::npos);
  CHECK((*status == 5) == (nlohmann::json::parse(std::ifstream(result)).at("gate").at("verdict") ==
                           "not usable"));

  const collect::JournalContents j = collect::readJournal(dir / "result.journal.jsonl");
  CHECK(j.strategy == "manual");
  CHECK(j.ended);
  CHECK(static_cast<int>(j.observations.size()) == recorded - 1);
  CHECK(static_cast<int>(j.protocol.targets.size()) == recorded);
  const CalibrationResult r = io::readResult(result);
  CHECK(static_cast<int>(r.residuals_mm.size()) == recorded - 1);
  std::error_code ec;
  fs::remove_all(dir, ec);
}

TEST_CASE("Ctrl-C in aecal collect --manual stops, keeps every observation, and resumes") {
  // The user records two observations and presses Ctrl-C (ISIG stays on in the raw terminal,
  // so the pty sends SIGINT). The run must end with the interrupted status (130) by its own
  // handler (its message, and a pause line in the journal: a process killed by the signal
  // would also exit 130, but writes neither), with both observations in the journal. Resumed,
  // it starts from those two, and a second Ctrl-C loses none of them.
  std::random_device rd;
  const fs::path dir = fs::temp_directory_path() / ("aecal_manual_int_" + std::to_string(rd()));
  fs::create_directories(dir);
  const fs::path result = dir / "result.json";
  const fs::path journal = dir / "result.journal.jsonl";
  int recorded = 0;
  {
    test::Child c({AECAL_EXE, "collect", "--manual", "--sim", "-o", result.string()}, true);
    INFO(c.output());
    REQUIRE(c.waitFor("recorded 0", 30s));
    recorded = recordAlong(c, "KkkJjj", 2);
    REQUIRE(recorded >= 2);
    c.write("\x03");
    REQUIRE(c.wait(30s) == 130);
    CHECK(c.output().find("interrupted: " + std::to_string(recorded) +
                          " observations are safe in") != std::string::npos);
    CHECK(c.output().find("aecal collect --resume " + journal.string()) != std::string::npos);
  }
  {
    const collect::JournalContents j = collect::readJournal(journal);
    CHECK_FALSE(j.ended);
    CHECK(static_cast<int>(j.observations.size()) == recorded);
    std::ifstream in(journal);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(text.find("interrupted by the user (Ctrl-C)") != std::string::npos);
  }
  {
    test::Child c({AECAL_EXE, "collect", "--resume", journal.string(), "-o", result.string()},
                  true);
    INFO(c.output());
    REQUIRE(c.waitFor("resuming in", 30s));
    CHECK(c.waitFor(std::to_string(recorded) + " observations so far", 5s));
    REQUIRE(c.waitFor("recorded " + std::to_string(recorded), 30s));  // the meter line
    c.write("\x03");
    REQUIRE(c.wait(30s) == 130);
    CHECK(c.output().find("interrupted: " + std::to_string(recorded) +
                          " observations are safe in") != std::string::npos);
  }
  const collect::JournalContents j = collect::readJournal(journal);
  CHECK(static_cast<int>(j.observations.size()) == recorded);
  CHECK_FALSE(fs::exists(result));  // nothing was solved: no result file pretends otherwise
  std::error_code ec;
  fs::remove_all(dir, ec);
}
