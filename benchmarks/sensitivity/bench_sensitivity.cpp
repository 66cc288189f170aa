// AE sensitivity under program control (issue 19, the paper's Discussion): on the simulator,
// the quick (+-30 deg) and wide (+-45 deg) protocols with three ways of setting the AE board:
//   hand    the board at its nominal setting; at an "AE not found" pause the simulated user
//           sets it to its maximum by hand and resumes (the paper's procedure);
//   max     set to its maximum from the start (the paper's runs: "setting the AE sensitivity at
//           its control boards to maximum");
//   auto    the engine sets it (aecal collect --ae-sensitivity auto, docs/collect.md).
// Per row: AE-not-found pauses per run, the true mid-plane error of the recorded observations,
// simulated machine time per observation (origin search and failed searches included; the
// user's time at a pause is not simulated), the sensitivity changes per run.
//
//   bench_sensitivity [--seeds N] [--journal-dir DIR]
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "../seed_args.hpp"
#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/forwarding_ae.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/sim_collect.hpp"

namespace fs = std::filesystem;
using namespace aecal;

namespace {

struct RunStats {
  bool completed = false;
  int pauses = 0;     ///< AE-not-found pauses
  double time_s = 0;  ///< simulated machine time of the run [s]
  double midplane_sum_mm = 0, midplane_max_mm = 0;
  double changes = 0;    ///< sensitivity changes (the engine's or the user's)
  double level_sum = 0;  ///< of the recorded observations' settings
  int recorded = 0;
};

/// Counts the sensitivity changes made through it.
class CountingAe final : public ForwardingAe {
 public:
  using ForwardingAe::ForwardingAe;
  void setSensitivity(double level) override {
    ae_.setSensitivity(level);
    ++changes;
  }
  int changes = 0;
};

RunStats runOnce(const Protocol& protocol, const std::string& strategy, const std::string& mode,
                 std::uint64_t seed, const fs::path& dir) {
  sim::World world(aecal::test::seededSimConfig(seed));
  collect::CollectOptions opt = aecal::test::optionsFor(world, strategy);
  const double max_level = world.ae().sensitivityRange().max;
  if (mode == "auto") opt.ae_sensitivity = collect::parseSensitivityMode("auto");
  if (mode == "max")
    opt.ae_sensitivity = collect::parseSensitivityMode(fmt::format("fixed:{}", max_level));
  const aecal::benchmarks::RunJournal journal_file(
      dir / fmt::format("bench-sens-{}-{}-{}-{}.jsonl", protocol.name, strategy, mode, seed));
  CountingAe ae(world.ae());
  RunStats s;
  {
    collect::JournalWriter journal = collect::JournalWriter::create(
        journal_file.path, protocol, world.teach(), opt.probe, strategy, {});
    collect::Collector c(world.robot(), ae, world.clock(), protocol, world.teach(), opt, journal);
    const double t0 = world.nowS();
    collect::CollectReport rep = c.run();
    while (rep.status == collect::Status::NotFound && s.pauses < 30) {
      ++s.pauses;
      fmt::print(stderr, "{} {} {} seed {}: paused at setting {}: {}\n", protocol.name, strategy,
                 mode, seed, ae.sensitivity().value_or(-1), rep.message);
      // The user at the pause: the board to its maximum by hand, then resume. At the maximum
      // already: nothing more a user can do with the board.
      if (ae.sensitivity() == max_level) break;
      ae.setSensitivity(max_level);
      rep = c.run();
    }
    s.completed = rep.status == collect::Status::Completed;
    if (!s.completed)
      fmt::print(stderr, "{} {} {} seed {}: ended {}: {}\n", protocol.name, strategy, mode, seed,
                 collect::toString(rep.status), rep.message);
    const auto obs = c.observations();
    s.time_s = world.nowS() - t0;
    for (const Observation& ob : obs) {
      const double y =
          std::abs(((ob.base_T_tool * world.trueToolTImage()).inverse() * world.trueAeBase()).y());
      s.midplane_sum_mm += y;
      s.midplane_max_mm = std::max(s.midplane_max_mm, y);
      s.level_sum += ob.ae_sensitivity.value_or(0.0);
    }
    s.changes = ae.changes;
    s.recorded = static_cast<int>(obs.size());
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const auto [seeds, dir] = aecal::benchmarks::parseSeedArgs(argc, argv, 3);
  fmt::print(
      "AE sensitivity on the simulator (default SimConfig: nominal 10, range 0-20), {} seeds per "
      "row; s/obs is simulated machine time per recorded observation (origin and failed "
      "searches included; a pause's human time not included).\n\n",
      seeds);
  fmt::print(
      "| protocol | strategy | sensitivity | completed | not-found pauses / run | mid-plane "
      "error mean / max [mm] | s/obs | changes / run | mean setting |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  std::vector<std::string> verdicts;
  for (const Protocol& protocol : {quickProtocol(), wideProtocol()}) {
    for (const std::string strategy : {"paper", "fast"}) {
      double hand_s = 0, hand_pauses = 0, auto_s = 0;
      for (const std::string mode : {"hand", "max", "auto"}) {
        RunStats agg;
        int completed = 0;
        for (int seed = 1; seed <= seeds; ++seed) {
          const RunStats r =
              runOnce(protocol, strategy, mode, static_cast<std::uint64_t>(seed), dir);
          completed += r.completed ? 1 : 0;
          agg.pauses += r.pauses;
          agg.time_s += r.time_s;
          agg.midplane_sum_mm += r.midplane_sum_mm;
          agg.midplane_max_mm = std::max(agg.midplane_max_mm, r.midplane_max_mm);
          agg.changes += r.changes / seeds;
          agg.level_sum += r.level_sum;
          agg.recorded += r.recorded;
        }
        const double pauses = static_cast<double>(agg.pauses) / seeds;
        // Pooled over the runs' recorded observations (a run that ended early adds its time and
        // its observations).
        const double recorded = std::max(1, agg.recorded);
        const double per_obs_s = agg.time_s / recorded;
        if (mode == "hand") {
          hand_s = per_obs_s;
          hand_pauses = pauses;
        }
        if (mode == "auto") auto_s = per_obs_s;
        fmt::print(
            "| {} | {} | {} | {}/{} | {:.1f} | {:.3f} / {:.3f} | {:.2f} | {:.1f} | {:.1f} |\n",
            protocol.name, strategy, mode, completed, seeds, pauses, agg.midplane_sum_mm / recorded,
            agg.midplane_max_mm, per_obs_s, agg.changes, agg.level_sum / recorded);
      }
      // "Almost by half": auto's time against hand's once each pause costs the user H seconds
      // (14 observations per run): halved when (hand + H pauses / 14) >= 2 auto.
      const double n = static_cast<double>(protocol.targets.size());
      std::string v = fmt::format("{} {}: auto / hand machine time {:.2f}", protocol.name, strategy,
                                  auto_s / hand_s);
      if (hand_pauses > 0) {
        const double h = (2.0 * auto_s - hand_s) * n / hand_pauses;
        v += h <= 0 ? "; halved without counting the user's time"
                    : fmt::format("; halved if each pause costs the user >= {:.0f} s", h);
      } else {
        v += "; no pauses to save";
      }
      verdicts.push_back(v);
    }
  }
  fmt::print("\n");
  for (const auto& v : verdicts) fmt::print("- {}\n", v);
  return 0;
}
