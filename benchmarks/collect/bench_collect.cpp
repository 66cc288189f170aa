// Collection efficiency on the simulator: for the quick (14) and full (40) protocols, the
// simulated time per observation, moves and TC reads per mid-plane search and the true
// mid-plane error, for the paper's search and the default ("fast") one, over several seeds;
// where the fast workflow's time goes (approach moves, search moves, AE frames, pose samples);
// then the wall time of a whole simulated 40-point collection in process.
//
//   bench_collect [--seeds N] [--journal-dir DIR]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "../seed_args.hpp"
#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/directivity.hpp"
#include "aecal/core/forwarding_ae.hpp"
#include "aecal/core/forwarding_robot.hpp"
#include "aecal/sim/world.hpp"
#include "aecal/solve/pipeline.hpp"
#include "aecal_test/sim_collect.hpp"

namespace fs = std::filesystem;
using namespace aecal;

namespace {

struct RunStats {
  bool completed = false;
  std::string status;
  std::size_t observations = 0;
  double sim_time_s = 0;        ///< whole run including the origin search [s]
  double per_obs_s = 0;         ///< per protocol observation (origin excluded) [s]
  double search_per_obs_s = 0;  ///< search part of it [s]
  double moves_per_search = 0, reads_per_search = 0;
  /// |y|, y the true elevational offset of the AE in the image of the recorded pose (the
  /// pose the observation holds, with X_true), and the mean of the signed y.
  double midplane_mean_mm = 0, midplane_max_mm = 0, midplane_signed_mm = 0;
  /// The same against the y the solve's directivity correction gives the AE (docs/solvers.md
  /// "Directivity correction"): what the solve's data are off the AE's true position.
  double corrected_mean_mm = 0, corrected_max_mm = 0;
  double crlb_ms_mm2 = 0;  ///< cramerRaoMeanSquareMm2 of the recorded profiles [mm^2]
  double wall_s = 0;
  /// Simulated time per observation in approach moves, search moves, AE frames [s] (origin
  /// included, divided by the protocol observations), and moves / pose samples per observation.
  double approach_move_s = 0, search_move_s = 0, read_s = 0, moving_read_s = 0;
  double approach_moves = 0, pose_samples = 0, sweeps = 0;
  std::string worst;  ///< label of the observation with the largest mid-plane error
};

/// Forwards to the simulator's devices and charges the simulated time each call takes to the
/// phase the engine last reported (approach = Moving, search = everything else).
struct Meter {
  sim::World& world;
  bool approaching = true;
  double approach_move_s = 0, search_move_s = 0, read_s = 0;
  int approach_moves = 0, poses = 0, sweeps = 0;
  double moving_read_s = 0;  ///< AE frames read while the arm moved (a sweep) [s]
};

class MeteredRobot final : public ForwardingRobot {
 public:
  explicit MeteredRobot(Meter& m) : ForwardingRobot(m.world.robot()), m_(m) {}
  Eigen::Isometry3d pose() override {
    ++m_.poses;
    return robot_.pose();
  }
  void moveTo(const Eigen::Isometry3d& T, const MoveLimits& l,
              std::chrono::milliseconds t) override {
    const double t0 = m_.world.nowS();
    robot_.moveTo(T, l, t);
    (m_.approaching ? m_.approach_move_s : m_.search_move_s) += m_.world.nowS() - t0;
    if (m_.approaching) ++m_.approach_moves;
  }
  bool startMove(const Eigen::Isometry3d& T, const MoveLimits& l) override {
    const double t0 = m_.world.nowS();
    const bool ok = robot_.startMove(T, l);
    (m_.approaching ? m_.approach_move_s : m_.search_move_s) += m_.world.nowS() - t0;
    // An approach's move blended into the sweep (started, then waited for) is an approach move.
    ++(m_.approaching ? m_.approach_moves : m_.sweeps);
    return ok;
  }

 private:
  Meter& m_;
};

/// The engine waits on the clock for a blended approach's move to end: that is approach time.
class MeteredClock final : public Clock {
 public:
  explicit MeteredClock(Meter& m) : m_(m) {}
  double nowS() const override { return m_.world.clock().nowS(); }
  void sleepForS(double duration_s) override {
    const double t0 = m_.world.nowS();
    m_.world.clock().sleepForS(duration_s);
    (m_.approaching ? m_.approach_move_s : m_.search_move_s) += m_.world.nowS() - t0;
  }

 private:
  Meter& m_;
};

class MeteredAe final : public ForwardingAe {
 public:
  explicit MeteredAe(Meter& m) : ForwardingAe(m.world.ae()), m_(m) {}
  AeReading read(std::chrono::milliseconds timeout) override {
    const double t0 = m_.world.nowS();
    const bool moving = m_.world.robot().isMoving();
    AeReading r = ae_.read(timeout);
    (moving ? m_.moving_read_s : m_.read_s) += m_.world.nowS() - t0;
    return r;
  }

 private:
  Meter& m_;
};

/// The mean over `obs` of the Cramer-Rao bound's square for the peak position of each recorded
/// TC profile [mm^2]: 1 / sum_k (d lambda_k / d mu)^2 / (s^2 lambda_k) over its samples, lambda
/// the simulator's mean TC there (its true beam and directivity), s the counting noise scale.
double cramerRaoMeanSquareMm2(const sim::World& world, const std::vector<Observation>& obs) {
  const Eigen::Isometry3d X = world.trueToolTImage();
  const double s2 = world.config().ae.tc_noise_scale * world.config().ae.tc_noise_scale;
  double sum = 0;
  int counted = 0;
  for (const Observation& ob : obs) {
    auto lambda = [&](double y_mm) {
      Eigen::Isometry3d along = Eigen::Isometry3d::Identity();
      along.translation().y() = y_mm;
      return world.truthAt(ob.base_T_tool * X * along * X.inverse()).tc_expected;
    };
    double info = 0;
    const double h = 1e-3;  // mm; lambda is smooth (a Gaussian times a quadratic)
    for (const TcSample& t : ob.tc_profile) {
      const double l = lambda(t.y_mm);
      if (!(l > 0)) continue;
      const double dl = (lambda(t.y_mm - h) - lambda(t.y_mm + h)) / (2 * h);
      info += dl * dl / (s2 * l);
    }
    if (info > 0) {
      sum += 1.0 / info;
      ++counted;
    }
  }
  return counted > 0 ? sum / counted : 0.0;
}

RunStats runOnce(const Protocol& protocol, const std::string& strategy, std::uint64_t seed,
                 const fs::path& dir) {
  sim::World world(aecal::test::seededSimConfig(seed));
  // As `aecal collect` does: the strategy's preset, the probe with the SOS from the water.
  collect::CollectOptions opt = aecal::test::optionsFor(world, strategy);
  // Measurement switches for docs/benchmarks.md's step-by-step table (defaults: off).
  if (std::getenv("AECAL_BENCH_NO_SWEEP")) opt.search.fast_sweep = false;
  if (const char* sd = std::getenv("AECAL_BENCH_SWEEP_SD"))
    opt.search.fast_sweep_sd_mm = std::atof(sd);
  if (std::getenv("AECAL_BENCH_GREEDY_ORDER")) opt.shortest_tour = false;
  if (std::getenv("AECAL_BENCH_NO_BLEND")) opt.blend_approach = false;
  // The AE board's setting as `aecal collect --ae-sensitivity` takes it (default: off, the
  // power-on setting; fixed:14 is a gain of 2 on the simulator, docs/simulator.md).
  if (const char* mode = std::getenv("AECAL_BENCH_SENSITIVITY"))
    opt.ae_sensitivity = collect::parseSensitivityMode(mode);
  const aecal::benchmarks::RunJournal journal_file(
      dir / fmt::format("bench-{}-{}-{}.jsonl", protocol.name, strategy, seed));
  const auto wall0 = std::chrono::steady_clock::now();
  collect::JournalWriter journal = collect::JournalWriter::create(
      journal_file.path, protocol, world.teach(), opt.probe, strategy, {});
  Meter meter{world};
  MeteredRobot robot(meter);
  MeteredAe ae(meter);
  MeteredClock clock(meter);
  collect::Collector collector(robot, ae, clock, protocol, world.teach(), opt, journal);
  const double t0 = world.nowS();
  const collect::CollectReport rep = collector.run(nullptr, [&](const collect::Progress& p) {
    meter.approaching = p.phase == collect::Phase::Moving;
  });
  // The observation's own mid-plane error: the AE's true y in the image of the pose it records.
  std::vector<double> errors, signed_y;
  for (const Observation& ob : collector.observations()) {
    const double y = ((ob.base_T_tool * world.trueToolTImage()).inverse() * world.trueAeBase()).y();
    signed_y.push_back(y);
    errors.push_back(std::abs(y));
  }
  RunStats s;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  s.completed = rep.status == collect::Status::Completed;
  s.status = std::string(collect::toString(rep.status)) + ": " + rep.message;
  {
    // The data the solve uses: the AE's true y against the y its directivity correction gives.
    Dataset d;
    d.observations = collector.observations();
    d.probe = opt.probe;
    const CalibrationResult r = calibrate(d);
    const auto dc = estimateDirectivityCorrection(d.observations, r.tool_T_image.linear());
    for (std::size_t i = 0; i < signed_y.size(); ++i) {
      const double e = std::abs(signed_y[i] - (dc ? dc->y_mm[i] : 0.0));
      s.corrected_mean_mm += e / static_cast<double>(signed_y.size());
      s.corrected_max_mm = std::max(s.corrected_max_mm, e);
    }
    s.crlb_ms_mm2 = cramerRaoMeanSquareMm2(world, d.observations);
  }
  s.observations = rep.recorded;
  s.sim_time_s = world.nowS() - t0;
  const auto costs = collector.costs();
  double total = 0, search = 0, moves = 0, reads = 0;
  for (const auto& c : costs) {
    total += c.approach_s + c.duration_s;
    search += c.duration_s;
    moves += c.moves;
    reads += c.reads;
  }
  const double n = std::max<double>(1.0, static_cast<double>(costs.size()));
  s.per_obs_s = total / n;
  s.search_per_obs_s = search / n;
  s.moves_per_search = moves / n;
  s.reads_per_search = reads / n;
  s.approach_move_s = meter.approach_move_s / n;
  s.search_move_s = meter.search_move_s / n;
  s.read_s = meter.read_s / n;
  s.moving_read_s = meter.moving_read_s / n;
  s.sweeps = meter.sweeps / n;
  s.approach_moves = meter.approach_moves / n;
  s.pose_samples = meter.poses / n;
  const auto observed = collector.observations();
  for (std::size_t i = 0; i < errors.size(); ++i) {
    s.midplane_mean_mm += errors[i] / static_cast<double>(errors.size());
    s.midplane_signed_mm += signed_y[i] / static_cast<double>(errors.size());
    if (errors[i] > s.midplane_max_mm && i < observed.size()) s.worst = observed[i].tags.at(0);
    s.midplane_max_mm = std::max(s.midplane_max_mm, errors[i]);
  }
  if (std::getenv("AECAL_BENCH_VERBOSE")) {
    const auto obs = collector.observations();
    for (std::size_t i = 0; i < obs.size(); ++i) {
      std::string prof;
      for (const auto& t : obs[i].tc_profile) prof += fmt::format(" {:.2f}:{}", t.y_mm, t.tc);
      fmt::print(stderr,
                 "{:>12} gap {:.2f} est {:d} moves {:>2} reads {:>3} approach {:.2f} s search "
                 "{:.2f} s |y| {:.3f} y {:+.3f} sigma {:.2f} |{}\n",
                 obs[i].tags.at(0), costs[i].gap_mm, costs[i].estimate_used, costs[i].moves,
                 costs[i].reads, costs[i].approach_s, costs[i].duration_s,
                 i < errors.size() ? errors[i] : -1.0, i < signed_y.size() ? signed_y[i] : 0.0,
                 costs[i].fitted_sigma_mm, prof);
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const auto [seeds, dir] = aecal::benchmarks::parseSeedArgs(argc, argv, 5);
  fmt::print(
      "Collection on the simulator (default SimConfig), {} seeds per row; times are "
      "simulated seconds per protocol observation (approach + search + record).\n\n",
      seeds);
  fmt::print(
      "| protocol | strategy | s/obs | search s/obs | moves/search | TC reads/search | "
      "mid-plane error mean / max [mm] | mean signed y [mm] | completed |\n");
  fmt::print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  std::vector<std::string> breakdown;
  for (const Protocol& protocol : {quickProtocol(), fullProtocol()}) {
    double per_obs[2] = {0, 0};
    int k = 0;
    for (const std::string strategy : {"paper", "fast"}) {
      RunStats agg;
      int completed = 0, worst_seed = 0;
      for (int seed = 1; seed <= seeds; ++seed) {
        const RunStats s = runOnce(protocol, strategy, static_cast<std::uint64_t>(seed), dir);
        completed += s.completed ? 1 : 0;
        if (!s.completed) fmt::print(stderr, "seed {}: {}\n", seed, s.status);
        agg.per_obs_s += s.per_obs_s / seeds;
        agg.search_per_obs_s += s.search_per_obs_s / seeds;
        agg.moves_per_search += s.moves_per_search / seeds;
        agg.reads_per_search += s.reads_per_search / seeds;
        agg.midplane_mean_mm += s.midplane_mean_mm / seeds;
        agg.midplane_signed_mm += s.midplane_signed_mm / seeds;
        agg.moving_read_s += s.moving_read_s / seeds;
        agg.sweeps += s.sweeps / seeds;
        if (s.midplane_max_mm > agg.midplane_max_mm) {
          worst_seed = seed;
          agg.worst = s.worst;
        }
        agg.midplane_max_mm = std::max(agg.midplane_max_mm, s.midplane_max_mm);
        agg.corrected_mean_mm += s.corrected_mean_mm / seeds;
        agg.crlb_ms_mm2 += s.crlb_ms_mm2 / seeds;
        agg.corrected_max_mm = std::max(agg.corrected_max_mm, s.corrected_max_mm);
        agg.approach_move_s += s.approach_move_s / seeds;
        agg.search_move_s += s.search_move_s / seeds;
        agg.read_s += s.read_s / seeds;
        agg.approach_moves += s.approach_moves / seeds;
        agg.pose_samples += s.pose_samples / seeds;
      }
      breakdown.push_back(fmt::format(
          "| {} | {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.0f} |",
          protocol.name, strategy, agg.approach_move_s, agg.approach_moves, agg.search_move_s,
          agg.read_s, agg.moving_read_s, agg.sweeps, agg.pose_samples));
      per_obs[k++] = agg.per_obs_s;
      fmt::print(stderr,
                 "{} {}: largest mid-plane error {:.3f} mm at seed {}, {}; against the solve's "
                 "directivity correction mean {:.3f}, largest {:.3f} mm; Cramer-Rao bound of "
                 "the recorded profiles' peak, rms {:.3f} mm\n",
                 protocol.name, strategy, agg.midplane_max_mm, worst_seed, agg.worst,
                 agg.corrected_mean_mm, agg.corrected_max_mm, std::sqrt(agg.crlb_ms_mm2));
      fmt::print(
          "| {} ({}) | {} | {:.2f} | {:.2f} | {:.1f} | {:.1f} | {:.3f} / {:.3f} | {:+.4f} | {}/{} "
          "|\n",
          protocol.name, protocol.targets.size(), strategy, agg.per_obs_s, agg.search_per_obs_s,
          agg.moves_per_search, agg.reads_per_search, agg.midplane_mean_mm, agg.midplane_max_mm,
          agg.midplane_signed_mm, completed, seeds);
    }
    fmt::print("| {} | fast / paper time | {:.2f} | | | | | | |\n", protocol.name,
               per_obs[1] / per_obs[0]);
  }
  fmt::print(
      "\nWhere the time goes, simulated s per observation (origin search included; pose samples "
      "cost no simulated time, on a UR they are the 500 Hz stream):\n\n"
      "| protocol | strategy | approach moves s | approach moves | search moves s | AE frames s | "
      "AE frames while moving s | moves while reading | pose samples |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const auto& line : breakdown) fmt::print("{}\n", line);
  // Wall time of a whole 40-point collection in process (best of 3; journal fsynced).
  for (const std::string strategy : {"fast", "paper"}) {
    double best = 1e9;
    for (int r = 0; r < 3; ++r)
      best = std::min(best, runOnce(fullProtocol(), strategy, 1, dir).wall_s);
    fmt::print("\nwall time, 40-point collection, {}: {:.3f} s (best of 3, journal in {})",
               strategy, best, dir.string());
  }
  fmt::print("\n");
  return 0;
}
