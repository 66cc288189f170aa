// Targets chosen during a run (CollectOptions::target_source, the hook of the adaptive
// protocol): the engine asks after the protocol's own targets, passes the current state,
// journals each choice before collecting it, and a resumed run collects a journaled choice
// instead of asking again. Also the journal's undo line (manual mode).
#include <filesystem>
#include <set>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

using aecal::test::optionsFor;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("aecal_target_source_" + std::to_string(::getpid()) + "_" + name);
  fs::remove(p);
  return p;
}

/// Hands out a fixed list; remembers what the engine showed it at each call.
class ScriptedSource final : public TargetSource {
 public:
  explicit ScriptedSource(std::vector<ProtocolTarget> list) : list_(std::move(list)) {}
  std::optional<ProtocolTarget> next(const TargetContext& c) override {
    seen_recorded.push_back(c.recorded.size());
    seen_estimate.push_back(c.estimate.has_value());
    // A target 2 m away along x cannot be reached inside the default 850 mm box.
    ProtocolTarget far;
    far.ae_xz_mm = Eigen::Vector2d(2000.0, 20.0);
    far_feasible = far_feasible || c.feasible(far);
    if (given_ >= list_.size()) return std::nullopt;
    REQUIRE(c.feasible(list_[given_]));
    return list_[given_++];
  }
  std::size_t budget() const override { return list_.size(); }
  std::string stopReason() const override { return "script done"; }
  std::vector<std::size_t> seen_recorded;
  std::vector<bool> seen_estimate;
  bool far_feasible = false;

 private:
  std::vector<ProtocolTarget> list_;
  std::size_t given_ = 0;
};

/// The quick protocol split: its first `n` targets as the fixed part, the rest scripted.
std::pair<Protocol, std::vector<ProtocolTarget>> split(std::size_t n) {
  Protocol fixed = quickProtocol();
  std::vector<ProtocolTarget> rest(fixed.targets.begin() + static_cast<long>(n),
                                   fixed.targets.end());
  fixed.targets.resize(n);
  fixed.name = "quick-head";
  return {fixed, rest};
}

}  // namespace

TEST_CASE("a target source extends the run after the protocol's own targets",
          "[collect][engine][sim][target_source]") {
  sim::World world(aecal::test::seededSimConfig(11));
  auto [fixed, rest] = split(6);
  auto source = std::make_shared<ScriptedSource>(rest);
  CollectOptions opt = optionsFor(world);
  opt.target_source = source;
  const fs::path path = scratch("extend.jsonl");
  JournalWriter journal = JournalWriter::create(path, fixed, world.teach(), opt.probe, "fast", {});
  Collector c(world.robot(), world.ae(), world.clock(), fixed, world.teach(), opt, journal);
  std::size_t last_n = 0;
  const CollectReport rep = c.run(nullptr, [&](const Progress& p) { last_n = p.n; });
  INFO(rep.message);
  REQUIRE(rep.status == Status::Completed);
  CHECK(rep.recorded == 14);
  CHECK(rep.total == 14);
  CHECK(rep.stop_reason == "script done");
  CHECK(rep.message.find("script done") != std::string::npos);
  CHECK(last_n == 14);  // fixed 6 + budget 8
  // Asked once per chosen target plus the final "no more"; each time after one more record.
  REQUIRE(source->seen_recorded.size() == rest.size() + 1);
  for (std::size_t k = 0; k < source->seen_recorded.size(); ++k)
    CHECK(source->seen_recorded[k] == 6 + k);
  // The online estimate starts at 5 observations, so the source always sees one.
  for (bool e : source->seen_estimate) CHECK(e);
  CHECK_FALSE(source->far_feasible);
  const JournalContents jc = readJournal(path);
  CHECK(jc.ended);
  REQUIRE(jc.protocol.targets.size() == 14);
  for (std::size_t k = 0; k < 14; ++k)
    CHECK(jc.protocol.targets[k].label == quickProtocol().targets[k].label);
  CHECK(jc.observations.size() == 14);
  fs::remove(path);
}

TEST_CASE("a resumed run collects a journaled choice before asking the source again",
          "[collect][engine][sim][target_source][faults]") {
  sim::World world(aecal::test::seededSimConfig(12));
  auto [fixed, rest] = split(5);
  CollectOptions opt = optionsFor(world);
  const fs::path path = scratch("resume.jsonl");
  std::size_t before = 0;
  {
    // Interrupt right after the first chosen target is journaled, before it is collected.
    auto source = std::make_shared<ScriptedSource>(rest);
    opt.target_source = source;
    JournalWriter journal =
        JournalWriter::create(path, fixed, world.teach(), opt.probe, "fast", {});
    Collector c(world.robot(), world.ae(), world.clock(), fixed, world.teach(), opt, journal);
    std::atomic<bool> stop{false};
    const CollectReport rep = c.run(&stop, [&](const Progress& p) {
      if (p.k == 6 && p.phase == Phase::Moving) stop = true;
    });
    REQUIRE(rep.status == Status::Interrupted);
    before = rep.recorded;
    CHECK(before == 5);
    CHECK(source->seen_recorded.size() == 1);
  }
  JournalContents jc = readJournal(path);
  REQUIRE(jc.protocol.targets.size() == 6);  // the choice survived the interruption
  CHECK(jc.observations.size() == before);
  {
    // The resumed source starts after what it already gave (the caller rebuilds it from the
    // journal); the engine must collect target 6 without asking.
    std::vector<ProtocolTarget> remaining(rest.begin() + 1, rest.end());
    auto source = std::make_shared<ScriptedSource>(remaining);
    opt.target_source = source;
    JournalWriter journal = JournalWriter::resume(path, jc);
    Collector c(world.robot(), world.ae(), world.clock(), jc, opt, journal);
    const CollectReport rep = c.run();
    REQUIRE(rep.status == Status::Completed);
    CHECK(rep.recorded == 14);
    REQUIRE_FALSE(source->seen_recorded.empty());
    CHECK(source->seen_recorded.front() == 6);  // asked only after the journaled choice was done
  }
  jc = readJournal(path);  // throws if a target were recorded twice
  std::set<int> targets;
  for (const auto& o : jc.observations) targets.insert(o.target);
  CHECK(targets.size() == 14);
  CHECK(jc.protocol.targets.size() == 14);
  fs::remove(path);
}

TEST_CASE("journal: chosen targets must come in order, and undo withdraws an observation",
          "[collect][journal]") {
  const fs::path path = scratch("undo.jsonl");
  Protocol p;
  p.name = "empty";
  ProbeGeometry probe;
  Teach teach;
  teach.base_t_Px = Eigen::Vector3d(10, 0, 0);
  teach.base_t_Py = Eigen::Vector3d(0, 10, 0);
  {
    JournalWriter w = JournalWriter::create(path, p, teach, probe, "manual", {});
    ProtocolTarget t;
    t.label = "a";
    w.writeTarget(0, t, 1.0);
    JournalObservation o;
    o.target = 0;
    o.observation.p_image = Eigen::Vector3d(1, 0, 20);
    w.writeObservation(o);
    w.writeUndo(0, 2.0);
    o.observation.p_image = Eigen::Vector3d(2, 0, 21);
    w.writeObservation(o);  // recorded again after the undo: not a duplicate
    w.writeUndo(0, 3.0);
    w.writeObservation(o);
  }
  JournalContents jc = readJournal(path);
  REQUIRE(jc.observations.size() == 1);
  CHECK(jc.observations[0].observation.p_image.x() == 2.0);
  {
    JournalWriter w = JournalWriter::resume(path, jc);
    w.writeUndo(5, 4.0);  // nothing to undo
  }
  CHECK_THROWS_AS(readJournal(path), ParseError);
  fs::remove(path);
  {
    JournalWriter w = JournalWriter::create(path, p, teach, probe, "manual", {});
    w.writeTarget(1, ProtocolTarget{}, 1.0);  // index 0 missing
  }
  CHECK_THROWS_AS(readJournal(path), ParseError);
  fs::remove(path);
}

namespace {

/// Asked once: notes the run's estimate and the frame planning uses, then ends the run.
class PlanningWitness final : public TargetSource {
 public:
  std::optional<ProtocolTarget> next(const TargetContext& c) override {
    if (!asked) {
      asked = true;
      if (c.estimate && c.estimate->corner_sigma_mm) {
        sigma_mm = c.estimate->corner_sigma_mm->maxCoeff();
        plans_with_estimate =
            (c.frame.tool_T_image.matrix() - c.estimate->tool_T_image.matrix()).norm() == 0.0;
      }
    }
    return std::nullopt;
  }
  std::size_t budget() const override { return 0; }
  std::string stopReason() const override { return "witnessed"; }
  bool asked = false;
  double sigma_mm = -1;
  bool plans_with_estimate = false;
};

/// Five targets turned by `deg` about image x or y (or not at all) at five AE positions.
Protocol fiveNear(double deg) {
  Protocol p;
  p.name = "five-near";
  const double r = deg * M_PI / 180.0;
  const std::vector<Eigen::Vector3d> rot = {
      {r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, 0}};
  const std::vector<Eigen::Vector2d> xz = {{-10, 14}, {10, 14}, {-8, 30}, {8, 30}, {0, 22}};
  for (std::size_t k = 0; k < 5; ++k)
    p.targets.push_back(ProtocolTarget{rot[k], xz[k], "near" + std::to_string(k)});
  return p;
}

}  // namespace

TEST_CASE("an online estimate plans the next targets only once it is sure of itself",
          "[collect][engine][sim][target_source]") {
  // Five searches turned by 2.5 deg explain the data with an X the estimate is unsure of (a
  // largest corner 1-sigma above the engine's 2 mm planning limit); turned by 15 deg, sure of
  // (below it). Either way the run has an estimate; only the sure one plans.
  for (const auto& [deg, sure] : {std::pair{2.5, false}, std::pair{15.0, true}}) {
    sim::World world(aecal::test::seededSimConfig(31));
    auto witness = std::make_shared<PlanningWitness>();
    CollectOptions opt = optionsFor(world);
    opt.target_source = witness;
    const Protocol protocol = fiveNear(deg);
    const fs::path path = scratch("witness.jsonl");
    JournalWriter journal =
        JournalWriter::create(path, protocol, world.teach(), opt.probe, "fast", {});
    Collector c(world.robot(), world.ae(), world.clock(), protocol, world.teach(), opt, journal);
    const CollectReport rep = c.run(nullptr, [](const Progress&) {});
    INFO(deg << " deg: " << rep.message << "; largest corner sigma " << witness->sigma_mm);
    REQUIRE(rep.status == Status::Completed);
    REQUIRE(witness->asked);
    REQUIRE(witness->sigma_mm > 0);
    CHECK((witness->sigma_mm < 2.0) == sure);
    CHECK(witness->plans_with_estimate == sure);
    fs::remove(path);
  }
}
