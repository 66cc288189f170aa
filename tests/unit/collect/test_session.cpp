// collect::Session against the simulator: a started run hands back the data set, the result and
// the statistics from memory, bit-identical to what the journal on disk gives when read back
// and solved (the path `aecal collect` took before Session) and to a run driven by hand with
// JournalWriter + Collector; a paused run resumes to the same; a complete journal is solved
// without being written to; a manual session journals its pause and closes the journal.
#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "aecal/collect/session.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return aecal::test::scratchFile("session", name); }

std::string fileText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

sim::SimConfig seeded(std::uint64_t seed) {
  sim::SimConfig c;
  c.seed = seed;
  return c;
}

/// Bitwise equality of two data sets' observations (poses, points, readings, times, tags).
void requireSameObservations(const Dataset& a, const Dataset& b) {
  REQUIRE(a.observations.size() == b.observations.size());
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    const Observation& x = a.observations[i];
    const Observation& y = b.observations[i];
    INFO("observation " << i);
    CHECK(x.base_T_tool.matrix() == y.base_T_tool.matrix());
    CHECK(x.p_image == y.p_image);
    CHECK(x.time_s == y.time_s);
    CHECK(x.tags == y.tags);
    CHECK(x.tc_profile.size() == y.tc_profile.size());
    CHECK(x.reading.has_value() == y.reading.has_value());
    // The robot's report before the move onto the peak (docs/collect.md "Search while moving").
    REQUIRE(x.reported_base_T_tool.has_value() == y.reported_base_T_tool.has_value());
    if (x.reported_base_T_tool)
      CHECK(x.reported_base_T_tool->matrix() == y.reported_base_T_tool->matrix());
  }
}

/// What the journal on disk gives: read back, the data set rebuilt, solved and its costs
/// summed, as `aecal collect` did before collect::Session.
struct FromJournal {
  Dataset dataset;
  CalibrationResult result;
  CollectionStats stats;
};
FromJournal fromJournal(const fs::path& path, const GateCriteria& gate) {
  const JournalContents c = readJournal(path);
  FromJournal j;
  j.dataset = datasetFromJournal(c, path.filename().string());
  j.result = solveCollected(j.dataset, gate);
  for (const auto& o : c.observations) {
    j.stats.moves += o.cost.moves;
    j.stats.reads += o.cost.reads;
    j.stats.search_s += o.cost.duration_s;
    j.stats.approach_s += o.cost.approach_s;
  }
  j.stats.observations = c.observations.size();
  return j;
}

}  // namespace

TEST_CASE("Session start: result, data set and statistics from memory equal the journal's",
          "[collect][session][sim]") {
  const fs::path path = scratch("start.jsonl");
  sim::World world(seeded(7));
  const CollectOptions opt = aecal::test::optionsFor(world);
  SessionOptions so;
  so.gate.max_corner_sigma_mm = 1.5;
  Session s = Session::start(path, {world.robot(), world.ae(), world.clock()}, quickProtocol(),
                             world.teach(), opt, {{"world", "sim"}}, so);
  REQUIRE(s.collector() != nullptr);
  CHECK_FALSE(s.isManual());
  const double t0 = world.nowS();
  const SessionResult r = s.run();
  REQUIRE(r.report.status == Status::Completed);
  REQUIRE(r.result.has_value());
  CHECK(r.run_s == world.nowS() - t0);
  CHECK(r.dataset.observations.size() == 14);

  const FromJournal j = fromJournal(path, so.gate);
  requireSameObservations(r.dataset, j.dataset);
  CHECK(r.dataset.provenance == j.dataset.provenance);
  CHECK(r.dataset.probe.sos_m_per_s == j.dataset.probe.sos_m_per_s);
  // Bit-identical: the same observations through the same solver.
  CHECK(r.result->tool_T_image.matrix() == j.result.tool_T_image.matrix());
  CHECK(r.result->P_base == j.result.P_base);
  CHECK(r.result->gate.max_corner_sigma_mm == so.gate.max_corner_sigma_mm);
  CHECK(r.stats.observations == j.stats.observations);
  CHECK(r.stats.moves == j.stats.moves);
  CHECK(r.stats.reads == j.stats.reads);
  CHECK(r.stats.search_s == j.stats.search_s);
  CHECK(r.stats.approach_s == j.stats.approach_s);
  CHECK(r.stats.secondsPerObservation() == (j.stats.search_s + j.stats.approach_s) / 14.0);
  CHECK(readJournal(path).ended);

  // The same seed driven by hand (JournalWriter + Collector, the pre-Session calls) gives the
  // same X bit for bit: Session adds no step of its own to the collection.
  const fs::path by_hand = scratch("by_hand.jsonl");
  sim::World again(seeded(7));
  {
    JournalWriter journal = JournalWriter::create(by_hand, quickProtocol(), again.teach(),
                                                  opt.probe, opt.strategy, {{"world", "sim"}});
    Collector c(again.robot(), again.ae(), again.clock(), quickProtocol(), again.teach(), opt,
                journal);
    REQUIRE(c.run().status == Status::Completed);
  }
  const FromJournal h = fromJournal(by_hand, so.gate);
  CHECK(h.result.tool_T_image.matrix() == r.result->tool_T_image.matrix());
  fs::remove(path);
  fs::remove(by_hand);
}

TEST_CASE("Session resume: a paused run continues to the journal's result, skips journaled",
          "[collect][session][sim]") {
  const fs::path path = scratch("resume.jsonl");
  sim::World world(seeded(4));
  // Move 16: mid-protocol (an approach and a sweep per observation).
  world.addFault(sim::Fault::byCount(sim::FaultKind::ProtectiveStop, 16, 1));
  CollectOptions opt = aecal::test::optionsFor(world);
  std::size_t before = 0;
  Dataset first;  // what the run held in memory when it paused
  {
    Session s = Session::start(path, {world.robot(), world.ae(), world.clock()}, quickProtocol(),
                               world.teach(), opt, {});
    const SessionResult r = s.run();
    REQUIRE(r.report.status == Status::ProtectiveStop);
    CHECK_FALSE(r.result.has_value());  // a paused run is not solved
    first = r.dataset;
    before = r.dataset.observations.size();
    REQUIRE(before > 0);
    REQUIRE(before < 14);
  }
  world.clearFaults();
  world.robot().unlockProtectiveStop();
  JournalContents jc = readJournal(path);
  REQUIRE(jc.observations.size() == before);
  // Give up on a target not yet recorded; resume takes the journal's strategy and probe.
  int skip = -1;
  for (int k = 0; k < 14 && skip < 0; ++k)
    if (!jc.hasTarget(k)) skip = k;
  opt.strategy = "paper";        // replaced by the journal's "fast"
  opt.probe.sos_m_per_s = 1000;  // replaced by the journal's probe
  Session s = Session::resume(path, jc, {world.robot(), world.ae(), world.clock()}, opt, {skip});
  CHECK(s.strategy() == "fast");
  const SessionResult r = s.run();
  REQUIRE(r.report.status == Status::Completed);
  REQUIRE(r.result.has_value());
  CHECK(r.dataset.observations.size() == 13);
  CHECK(r.dataset.probe.sos_m_per_s == jc.probe.sos_m_per_s);
  const JournalContents done = readJournal(path);
  CHECK(done.isSkipped(skip));
  CHECK_FALSE(done.hasTarget(skip));
  // The resumed observations were searched by the journal's strategy and localised with its
  // probe, not with the caller's "paper" and 1000 m/s (the same function, so exactly equal).
  for (std::size_t i = before; i < done.observations.size(); ++i) {
    const JournalObservation& o = done.observations[i];
    CHECK(o.cost.strategy == "fast");
    REQUIRE(o.observation.reading.has_value());
    CHECK(localise(*o.observation.reading, jc.probe) == o.observation.p_image);
  }
  const FromJournal j = fromJournal(path, {});
  requireSameObservations(r.dataset, j.dataset);
  for (std::size_t i = 0; i < before; ++i) {
    CHECK(r.dataset.observations[i].base_T_tool.matrix() ==
          jc.observations[i].observation.base_T_tool.matrix());
    // The robot's reports recorded before the pause come back from the journal bit for bit:
    // the resumed data set has them as the interrupted run had them.
    REQUIRE(first.observations[i].reported_base_T_tool.has_value());
    REQUIRE(r.dataset.observations[i].reported_base_T_tool.has_value());
    CHECK(r.dataset.observations[i].reported_base_T_tool->matrix() ==
          first.observations[i].reported_base_T_tool->matrix());
  }
  for (const Observation& o : r.dataset.observations) CHECK(o.reported_base_T_tool.has_value());
  CHECK(r.result->tool_T_image.matrix() == j.result.tool_T_image.matrix());
  CHECK(r.stats.moves == j.stats.moves);
  fs::remove(path);
}

TEST_CASE("Session resume of a complete journal solves it and leaves the file as it is",
          "[collect][session][sim]") {
  const fs::path path = scratch("complete.jsonl");
  sim::World world(seeded(2));
  const CollectOptions opt = aecal::test::optionsFor(world);
  {
    Session s = Session::start(path, {world.robot(), world.ae(), world.clock()}, quickProtocol(),
                               world.teach(), opt, {});
    REQUIRE(s.run().report.status == Status::Completed);
  }
  const std::string text = fileText(path);
  Session s =
      Session::resume(path, readJournal(path), {world.robot(), world.ae(), world.clock()}, opt);
  CHECK(s.isComplete());
  CHECK(s.collector() == nullptr);
  const SessionResult r = s.run();  // nothing to collect: finish()
  REQUIRE(r.report.status == Status::Completed);
  CHECK(r.run_s == 0);
  const FromJournal j = fromJournal(path, {});
  CHECK(r.result->tool_T_image.matrix() == j.result.tool_T_image.matrix());
  CHECK(r.stats.reads == j.stats.reads);
  CHECK(fileText(path) == text);
  CHECK_THROWS_AS(Session::resume(path, readJournal(path),
                                  {world.robot(), world.ae(), world.clock()}, opt, {3}),
                  InvalidArgument);
  fs::remove(path);
}

TEST_CASE("Session manual: a pause is journaled and the journal closed, resumable in manual mode",
          "[collect][session][sim]") {
  const fs::path path = scratch("manual.jsonl");
  sim::World world(seeded(3));
  ManualOptions mo;
  mo.probe = world.localisingProbe();
  {
    Session s =
        Session::startManual(path, {world.robot(), world.ae(), world.clock()}, world.teach(), mo,
                             {{"world", "sim"}}, Eigen::Isometry3d::Identity());
    REQUIRE(s.manual() != nullptr);
    CHECK(s.isManual());
    CHECK(s.strategy() == kManualStrategy);
    const SessionResult r = s.pause(Status::Interrupted, "interrupted by the user (Ctrl-C)");
    CHECK(r.report.status == Status::Interrupted);
    CHECK_FALSE(r.result.has_value());
    CHECK(r.dataset.observations.empty());
  }
  const std::string text = fileText(path);
  CHECK(text.find("\"type\":\"pause\"") != std::string::npos);
  const JournalContents jc = readJournal(path);
  CHECK(jc.strategy == kManualStrategy);
  CHECK_FALSE(jc.ended);
  Session s = Session::resume(path, jc, {world.robot(), world.ae(), world.clock()}, {}, {}, mo);
  CHECK(s.isManual());
  CHECK(s.manual()->recorded() == 0);
  fs::remove(path);
}
