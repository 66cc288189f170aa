// The visit order (collect/tour.hpp, docs/collect.md "Visit order") and the blended approach
// (docs/collect.md "Blended approach"): the local search on small cost matrices, the shortest
// tour against the nearest-orientation order on the named protocols, and on the simulator that
// every move sent keeps the true AE in front of the probe face, that the blend drops the settle,
// and that a resumed run visits the targets as the uninterrupted one did.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <numeric>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/collect/safety.hpp"
#include "aecal/collect/tour.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

using aecal::test::optionsFor;
using aecal::test::seededSimConfig;

namespace {

fs::path scratch(const std::string& name) { return aecal::test::scratchFile("collect_tour", name); }

/// Costs |x_a - x_b| between points on a line.
TourCosts lineCosts(const std::vector<double>& x) {
  TourCosts c(x.size(), std::vector<double>(x.size(), 0.0));
  for (std::size_t a = 0; a < x.size(); ++a)
    for (std::size_t b = 0; b < x.size(); ++b) c[a][b] = std::abs(x[a] - x[b]);
  return c;
}

/// A Robot that forwards to the simulated arm (startMove included) and remembers every move it
/// was sent: from where the arm truly was, to where, whether started, and in which phase.
class RecordingRobot final : public Robot {
 public:
  explicit RecordingRobot(sim::World& w) : w_(w) {}
  struct Sent {
    Eigen::Isometry3d from, to;
    bool started = false;
    bool approach = false;
  };
  Eigen::Isometry3d pose() override { return w_.robot().pose(); }
  void moveTo(const Eigen::Isometry3d& T, const MoveLimits& l,
              std::chrono::milliseconds t) override {
    sent.push_back({w_.robot().truePose(), T, false, approaching});
    w_.robot().moveTo(T, l, t);
  }
  bool startMove(const Eigen::Isometry3d& T, const MoveLimits& l) override {
    sent.push_back({w_.robot().truePose(), T, true, approaching});
    unseen = lag && approaching;
    return w_.robot().startMove(T, l);
  }
  bool supportsStartMove() const override { return true; }
  bool moveInProgress() override {
    if (unseen) {
      unseen = false;
      return false;  // as a controller that reports the move only once its program runs
    }
    return w_.robot().moveInProgress();
  }
  void stop() noexcept override { w_.robot().stop(); }
  RobotState state() override { return w_.robot().state(); }
  std::string name() const override { return w_.robot().name(); }
  std::vector<Sent> sent;
  bool approaching = false;
  /// After an approach's startMove, the first moveInProgress() says false.
  bool lag = false;
  bool unseen = false;

 private:
  sim::World& w_;
};

/// The tour's frame as the engine has it after aligning the origin: the taught X, the origin
/// pose and P from the origin search (the journal's origin line).
PlanningFrame tourFrame(const Collector& c, const JournalContents& jc) {
  PlanningFrame f;
  f.tool_T_image = c.teachEstimate().tool_T_image;
  f.base_T_tool_origin = jc.origin->observation.base_T_tool;
  f.P_base = f.base_T_tool_origin * (f.tool_T_image * jc.origin->observation.p_image);
  return f;
}

std::vector<std::size_t> allTargets(const Protocol& p) {
  std::vector<std::size_t> v(p.targets.size());
  std::iota(v.begin(), v.end(), 0);
  return v;
}

}  // namespace

TEST_CASE("shortestTour improves the nearest neighbour by local search", "[collect][tour]") {
  // Start at 0, nodes at 1, -2 and 4 on a line: the nearest neighbour goes 1, -2, 4 (1 + 3 + 6
  // = 10); the shortest is -2, 1, 4 (2 + 3 + 3 = 8), one reversal away.
  const TourCosts c = lineCosts({0.0, 1.0, -2.0, 4.0});
  const std::vector<std::size_t> nodes{1, 2, 3};
  CHECK(tourTimeS(c, 0, {1, 2, 3}) == Approx(10.0));
  const std::vector<std::size_t> t = shortestTour(c, 0, nodes);
  CHECK(t == std::vector<std::size_t>{2, 1, 3});
  CHECK(tourTimeS(c, 0, t) == Approx(8.0));
  // From a scrambled start order too, and the same answer every time.
  CHECK(shortestTour(c, 0, nodes, {{3, 1, 2}}) == t);
  CHECK(shortestTour(c, 0, nodes, {{3, 1, 2}}) == shortestTour(c, 0, nodes, {{3, 1, 2}}));
  CHECK_THROWS_AS(shortestTour(c, 0, {1, 4}), InvalidArgument);
  CHECK_THROWS_AS(shortestTour(c, 0, {0, 1}), InvalidArgument);
  CHECK_THROWS_AS(shortestTour(c, 0, nodes, {{1, 2}}), InvalidArgument);
  CHECK(shortestTour(c, 0, {}).empty());
}

TEST_CASE("shortestTour on asymmetric costs is never longer than its initial orders",
          "[collect][tour]") {
  // 12 nodes, costs from a fixed integer hash (portable): asymmetric, no structure.
  const std::size_t n = 12;
  TourCosts c(n, std::vector<double>(n, 0.0));
  std::uint32_t h = 12345;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b) {
      h = h * 1664525u + 1013904223u;
      c[a][b] = a == b ? 0.0 : 1.0 + static_cast<double>(h >> 16) / 65536.0;
    }
  std::vector<std::size_t> nodes(n - 1);
  std::iota(nodes.begin(), nodes.end(), 1);
  std::vector<std::size_t> reversed(nodes.rbegin(), nodes.rend());
  const std::vector<std::size_t> t = shortestTour(c, 0, nodes, {nodes, reversed});
  std::vector<std::size_t> sorted = t;
  std::sort(sorted.begin(), sorted.end());
  CHECK(sorted == nodes);
  CHECK(tourTimeS(c, 0, t) <= tourTimeS(c, 0, nodes) + 1e-12);
  CHECK(tourTimeS(c, 0, t) <= tourTimeS(c, 0, reversed) + 1e-12);
  // A local optimum: no single move of one node to another place shortens it.
  for (std::size_t i = 0; i < t.size(); ++i)
    for (std::size_t j = 0; j < t.size(); ++j) {
      std::vector<std::size_t> q = t;
      const std::size_t k = q[i];
      q.erase(q.begin() + static_cast<std::ptrdiff_t>(i));
      q.insert(q.begin() + static_cast<std::ptrdiff_t>(j), k);
      CHECK(tourTimeS(c, 0, q) >= tourTimeS(c, 0, t) - 1e-9);
    }
}

TEST_CASE("the shortest tour plans no longer than the nearest orientation and shorter on full",
          "[collect][tour]") {
  // The plan with the simulator's true X and P from its taught origin: the tour starts from the
  // greedy order, so it can only be shorter; on the full protocol the greedy order's late jumps
  // between far orientations leave time to gain.
  sim::World world(seededSimConfig(2));
  PlanningFrame frame;
  frame.tool_T_image = world.trueToolTImage();
  frame.P_base = world.trueAeBase();
  frame.base_T_tool_origin = world.teach().base_T_tool_O;
  const CollectOptions opt = optionsFor(world, "fast");
  double gain_full = 0;
  for (const std::string name : {"quick", "full", "wide"}) {
    INFO(name);
    const Protocol protocol = *namedProtocol(name);
    for (const bool blended : {false, true}) {
      INFO("blended " << blended);
      const VisitPlanner vp(frame, protocol, protocol.targets.size(), opt, world.teach().base_up,
                            blended);
      const std::size_t o = vp.originNode();
      const std::vector<std::size_t> greedy = vp.nearestOrientation(o, allTargets(protocol));
      CHECK(greedy == protocolVisitOrder(protocol, protocol.targets.size(), true));
      const std::vector<std::size_t> tour = vp.tour(o, allTargets(protocol));
      std::vector<std::size_t> sorted = tour;
      std::sort(sorted.begin(), sorted.end());
      CHECK(sorted == allTargets(protocol));
      const double t_tour = vp.timeS(o, tour), t_greedy = vp.timeS(o, greedy);
      CHECK(t_tour <= t_greedy + 1e-9);
      CHECK(t_tour < VisitPlanner::kRefusedS);  // no leg the safety limits refuse
      // Every leg of the tour: one straight move the clearance proof passes (judged with the
      // true X and P, which this plan used), or the detour: a raised leg that passes it, then
      // straight down to the search start.
      std::size_t at = o;
      int detours = 0;
      for (const std::size_t k : tour) {
        const std::vector<Eigen::Isometry3d> moves = vp.approachMoves(at, k);
        REQUIRE_FALSE(moves.empty());
        REQUIRE(moves.size() <= 2);
        const Eigen::Isometry3d from =
            at == o ? frame.base_T_tool_origin : planTargetPose(frame, protocol.targets[at]);
        const PathClearance cl =
            straightPathClearance(from, moves[0], frame.tool_T_image, frame.P_base,
                                  world.teach().base_up, 0.5 * opt.probe.aperture_mm);
        if (moves.size() == 1) {
          CHECK(cl.ae_depth_min_mm >= opt.approach_margin_mm);
          CHECK(cl.face_drop_max_mm <= opt.approach_face_drop_mm);
        } else {
          ++detours;
          const Eigen::Vector3d down = moves[1].translation() - moves[0].translation();
          CHECK(moves[0].linear().isApprox(moves[1].linear(), 1e-12));
          CHECK(down.normalized().dot(world.teach().base_up) == Approx(-1.0));
          // A raise below the full clearance was chosen because its raised leg passes the
          // proof; the full clearance is the paper's raise, taken without one.
          if (down.norm() < opt.clearance_mm - 1e-9) {
            CHECK(cl.ae_depth_min_mm >= opt.approach_margin_mm);
            CHECK(cl.face_drop_max_mm <= opt.approach_face_drop_mm);
          }
        }
        at = k;
      }
      INFO("detours " << detours);
      if (name == "full" && blended) gain_full = t_greedy - t_tour;
    }
  }
  // At least a tenth of a second per observation over the 40 targets.
  CHECK(gain_full > 4.0);
}

TEST_CASE("tour and blended approach: every move sent keeps the true AE in front of the face",
          "[collect][tour][sim][safety]") {
  // As "fast approach: every straight move keeps the true AE in front of the probe face"
  // (test_engine_sim.cpp), now with a robot that can start moves: the approaches are blended
  // into the sweeps and the targets visited in the shortest tour. Judged with the simulator's
  // true X and P from where the arm truly was when each move was sent (a sweep may have been
  // stopped part way): the AE at least the margin less the plan's error (< 3 mm) in front of
  // the face plane, 2 mm.
  for (const std::string protocol_name : {"quick", "full"}) {
    INFO(protocol_name);
    sim::World world(seededSimConfig(3));
    RecordingRobot arm(world);
    const CollectOptions opt = optionsFor(world, "fast");
    const Protocol protocol = *namedProtocol(protocol_name);
    const fs::path path = scratch("clear.jsonl");
    JournalWriter journal =
        JournalWriter::create(path, protocol, world.teach(), opt.probe, "fast", {});
    Collector c(arm, world.ae(), world.clock(), protocol, world.teach(), opt, journal);
    const CollectReport rep =
        c.run(nullptr, [&](const Progress& p) { arm.approaching = p.phase == Phase::Moving; });
    REQUIRE(rep.status == Status::Completed);
    double worst = 1e9;
    int approach_moves = 0, approach_started = 0;
    for (const RecordingRobot::Sent& m : arm.sent) {
      const PathClearance cl =
          straightPathClearance(m.from, m.to, world.trueToolTImage(), world.trueAeBase(),
                                world.teach().base_up, 0.5 * opt.probe.aperture_mm);
      worst = std::min(worst, cl.ae_depth_min_mm);
      if (m.approach) {
        ++approach_moves;
        approach_started += m.started ? 1 : 0;
      }
    }
    CHECK(worst >= 2.0);
    // Every approach was blended (the origin's included: its search sweeps too).
    CHECK(approach_moves >= static_cast<int>(protocol.targets.size()));
    CHECK(approach_started == approach_moves);
    // The order run: no longer in planned time than the nearest-orientation order.
    const JournalContents jc = readJournal(path);
    REQUIRE(jc.origin.has_value());
    const VisitPlanner vp(tourFrame(c, jc), protocol, protocol.targets.size(), opt,
                          world.teach().base_up, true);
    std::vector<std::size_t> visited;
    for (const auto& o : jc.observations) visited.push_back(static_cast<std::size_t>(o.target));
    const std::size_t o = vp.originNode();
    CHECK(vp.timeS(o, visited) <= vp.timeS(o, vp.nearestOrientation(o, allTargets(protocol))));
    fs::remove(path);
  }
}

TEST_CASE("a blended approach does not wait for the settle", "[collect][tour][sim]") {
  // With a settle of 5 s, an approach that waits for it (a blocking move) takes more than 5 s;
  // blended, each takes its program starts and its motion: at most a raise and a descent, the
  // largest rotation between quick's targets (60 deg) at 30 deg/s 2.1 s, the descent 0.6 s.
  sim::SimConfig cfg = seededSimConfig(4);
  cfg.robot.settle_s = 5.0;
  for (const bool blend : {true, false}) {
    INFO("blend " << blend);
    sim::World world(cfg);
    CollectOptions opt = optionsFor(world, "fast");
    opt.blend_approach = blend;
    const fs::path path = scratch("settle.jsonl");
    JournalWriter journal =
        JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
    Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
                journal);
    REQUIRE(c.run().status == Status::Completed);
    double longest = 0, shortest = 1e9;
    for (const SearchCost& k : c.costs()) {
      longest = std::max(longest, k.approach_s);
      shortest = std::min(shortest, k.approach_s);
    }
    if (blend)
      CHECK(longest < cfg.robot.settle_s);
    else
      CHECK(shortest > cfg.robot.settle_s);
    fs::remove(path);
  }
}

TEST_CASE("an interrupted and resumed collection visits the targets as the uninterrupted one",
          "[collect][tour][sim]") {
  // The next target is a function of the journal's state (teach, origin, what is recorded):
  // the resumed run plans what is left from the last target recorded, as the uninterrupted
  // run did at that point, though the online estimates and the noise differ after the stop.
  std::vector<int> order[2];
  for (const bool interrupt : {false, true}) {
    sim::World world(seededSimConfig(7));
    const CollectOptions opt = optionsFor(world, "fast");
    const Protocol protocol = fullProtocol();
    const fs::path path = scratch("resume_order.jsonl");
    {
      JournalWriter journal =
          JournalWriter::create(path, protocol, world.teach(), opt.probe, "fast", {});
      Collector c(world.robot(), world.ae(), world.clock(), protocol, world.teach(), opt, journal);
      std::atomic<bool> stop{false};
      const CollectReport rep = c.run(&stop, [&](const Progress& p) {
        if (interrupt && p.recorded >= 9) stop = true;
      });
      REQUIRE(rep.status == (interrupt ? Status::Interrupted : Status::Completed));
    }
    if (interrupt) {
      world.robot().unlockProtectiveStop();
      JournalContents jc = readJournal(path);
      JournalWriter journal = JournalWriter::resume(path, jc);
      Collector c(world.robot(), world.ae(), world.clock(), jc, opt, journal);
      REQUIRE(c.run().status == Status::Completed);
    }
    for (const auto& o : readJournal(path).observations) order[interrupt].push_back(o.target);
    fs::remove(path);
  }
  REQUIRE(order[0].size() == 40);
  CHECK(order[1] == order[0]);
  // And not the nearest-orientation order (else the check above would not test the tour).
  const std::vector<std::size_t> greedy = protocolVisitOrder(fullProtocol(), 40, true);
  CHECK_FALSE(std::equal(order[0].begin(), order[0].end(), greedy.begin(),
                         [](int a, std::size_t b) { return static_cast<std::size_t>(a) == b; }));
}

TEST_CASE("a blended approach waits until the arm is where it was sent", "[collect][tour][sim]") {
  // A robot that says "not moving" once right after an approach's move is started (before
  // its program runs): the engine must not take that for the end of the move, else the sweep
  // would start from part way along the approach, on a path no clearance proof passed. Every
  // sweep that follows an approach must start within the arrival tolerance (1 mm) plus the
  // arm's repeatability (0.1 mm) of the approach's last pose.
  sim::World world(seededSimConfig(5));
  RecordingRobot arm(world);
  arm.lag = true;
  const CollectOptions opt = optionsFor(world, "fast");
  const fs::path path = scratch("lag.jsonl");
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
  Collector c(arm, world.ae(), world.clock(), quickProtocol(), world.teach(), opt, journal);
  const CollectReport rep =
      c.run(nullptr, [&](const Progress& p) { arm.approaching = p.phase == Phase::Moving; });
  REQUIRE(rep.status == Status::Completed);
  int checked = 0;
  for (std::size_t i = 1; i < arm.sent.size(); ++i) {
    if (!arm.sent[i - 1].approach || arm.sent[i].approach) continue;
    ++checked;
    CHECK((arm.sent[i].from.translation() - arm.sent[i - 1].to.translation()).norm() <= 1.1);
  }
  CHECK(checked >= 14);
  fs::remove(path);
}
