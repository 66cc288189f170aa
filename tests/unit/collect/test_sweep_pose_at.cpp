// The sweep's pairing of AE frames with poses (engine_axis.cpp): Robot::poseAt at the frame's
// stamp less the AE latency when the robot keeps a stamped stream (the UR adapter), else the
// poses reported after the frame, exactly as before (the simulator).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <type_traits>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/forwarding_robot.hpp"
#include "aecal/core/motion.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

namespace {

/// The simulator's robot with a stamped stream: poseAt(t) records t and answers the reported
/// pose moved by `shift_mm` along the true image y (or nothing, like a robot without one).
class StampedRobot final : public ForwardingRobot {
 public:
  StampedRobot(sim::World& w, bool answer, double shift_mm)
      : ForwardingRobot(w.robot()), world_(w), answer_(answer), shift_mm_(shift_mm) {}
  std::optional<Eigen::Isometry3d> poseAt(double t_s) override {
    asked.push_back(t_s);
    if (!answer_) return std::nullopt;
    return translateImage(robot_.pose(), world_.trueToolTImage(),
                          Eigen::Vector3d(0.0, shift_mm_, 0.0));
  }
  std::vector<double> asked;

 private:
  sim::World& world_;
  bool answer_;
  double shift_mm_;
};

/// The simulator's AE, remembering every reading's stamp.
class StampedAe final : public AeSensor {
 public:
  explicit StampedAe(sim::World& w) : w_(w) {}
  AeReading read(std::chrono::milliseconds timeout) override {
    AeReading r = w_.ae().read(timeout);
    stamps.push_back(r.t_s);
    return r;
  }
  std::string name() const override { return w_.ae().name(); }
  std::vector<double> stamps;

 private:
  sim::World& w_;
};

struct Run {
  std::vector<Observation> obs;
  std::vector<double> asked, stamps, signed_y;
};

/// A quick-protocol collection on seed 4 through `robot` / `ae` built on `world`.
template <class MakeRobot>
Run collectWith(const std::optional<double>& latency_s, MakeRobot make_robot,
                const std::string& name) {
  sim::World world(aecal::test::seededSimConfig(4));
  CollectOptions opt = aecal::test::optionsFor(world);
  opt.ae_latency_s = latency_s;
  const fs::path path = aecal::test::scratchFile("collect_sweep_pose_at", name + ".jsonl");
  fs::remove(path);
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, opt.strategy, {});
  auto robot = make_robot(world);
  StampedAe ae(world);
  Collector c(*robot, ae, world.clock(), quickProtocol(), world.teach(), opt, journal);
  const CollectReport rep = c.run();
  REQUIRE(rep.status == Status::Completed);
  Run out;
  out.obs = c.observations();
  if constexpr (std::is_same_v<decltype(robot), std::unique_ptr<StampedRobot>>)
    out.asked = robot->asked;
  out.stamps = ae.stamps;
  for (const Observation& ob : out.obs)
    out.signed_y.push_back(
        ((ob.base_T_tool * world.trueToolTImage()).inverse() * world.trueAeBase()).y());
  fs::remove(path);
  return out;
}

/// How many of `asked` are exactly a stamp less `latency_s`.
std::size_t pairedAt(const Run& r, double latency_s) {
  std::size_t n = 0;
  for (double t : r.asked)
    if (std::any_of(r.stamps.begin(), r.stamps.end(),
                    [&](double s) { return s - latency_s == t; }))
      ++n;
  return n;
}

}  // namespace

TEST_CASE("a sweep asks poseAt at each frame's stamp less the AE latency", "[collect][sweep]") {
  SECTION("a latency given") {
    const Run r = collectWith(
        0.004, [](sim::World& w) { return std::make_unique<StampedRobot>(w, false, 0.0); },
        "given");
    REQUIRE(r.asked.size() > 14 * 10);  // every frame of every sweep
    CHECK(pairedAt(r, 0.004) == r.asked.size());
  }
  SECTION("the default: half the measured frame period plus one reading's line time") {
    // The simulator's frames come every 1/30 s; at 115200 baud a 20-byte line takes
    // 200/115200 s: 1/60 + 1/576 = 0.0184028 s.
    CHECK(defaultAeLatencyS(aeLineTimeS(115200.0), 1.0 / 30.0) ==
          Approx(1.0 / 60.0 + 1.0 / 576.0).epsilon(1e-12));
    const Run r = collectWith(
        std::nullopt, [](sim::World& w) { return std::make_unique<StampedRobot>(w, false, 0.0); },
        "default");
    REQUIRE(!r.asked.empty());
    std::size_t near = 0;
    for (double t : r.asked)
      for (double s : r.stamps)
        if (std::abs(s - (1.0 / 60.0 + 1.0 / 576.0) - t) < 1e-9) {
          ++near;
          break;
        }
    CHECK(near == r.asked.size());
  }
}

TEST_CASE("a robot without a stamped stream sweeps exactly as before, one with it is used",
          "[collect][sweep]") {
  const Run plain = collectWith(
      std::nullopt, [](sim::World& w) { return std::make_unique<ForwardingRobot>(w.robot()); },
      "plain");
  const Run none = collectWith(
      std::nullopt, [](sim::World& w) { return std::make_unique<StampedRobot>(w, false, 0.0); },
      "none");
  // poseAt answering nothing: the same run, bit for bit.
  REQUIRE(plain.obs.size() == none.obs.size());
  for (std::size_t i = 0; i < plain.obs.size(); ++i) {
    CHECK(plain.obs[i].base_T_tool.matrix() == none.obs[i].base_T_tool.matrix());
    CHECK(plain.obs[i].reading->dly_samples == none.obs[i].reading->dly_samples);
  }
  // poseAt answering a pose 0.5 mm further along image y than the arm is: the sweeps place
  // every frame, and so the recorded pose, 0.5 mm along y, and the AE's true y in the recorded
  // image is -0.5 mm on average (give or take the fit's 0.06 mm and the directivity's 0.1 mm,
  // test_engine_sim.cpp; the mean of 14 more tightly).
  const Run shifted = collectWith(
      std::nullopt, [](sim::World& w) { return std::make_unique<StampedRobot>(w, true, 0.5); },
      "shifted");
  double mean_plain = 0, mean_shifted = 0;
  for (double y : plain.signed_y) mean_plain += y / static_cast<double>(plain.signed_y.size());
  for (double y : shifted.signed_y)
    mean_shifted += y / static_cast<double>(shifted.signed_y.size());
  CHECK(std::abs(mean_plain) < 0.1);
  CHECK(mean_shifted == Approx(-0.5).margin(0.15));
}
