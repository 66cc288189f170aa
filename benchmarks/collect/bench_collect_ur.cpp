// Collection through the UR adapter (issue 18 §2): the real UrRobot (RTDE, URScript, dashboard
// on loopback) and the serial AE adapter (the board on a pty) against the simulator's servers
// in this process (what aecal-sim serves), in scaled time. Rows: stop and go (the fast search
// without its sweep: what the adapter did before it could start a move), the sweep with each
// frame paired with UrRobot::poseAt at the default latency (the one aecal-sim's board has,
// docs/simulator.md "aecal-sim's AE timing"), at a latency one frame too long (what a wrong
// --ae-latency costs), and with the pose read after the frame (no poseAt). Times are simulated seconds (wall x the
// time scale) per protocol observation, approach + search + record, the origin excluded;
// mid-plane error = |y|, y the AE's true elevational offset in the image of the recorded pose.
//
//   bench_collect_ur [--seeds N] [--time-scale K] [--protocol quick|full]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "../seed_args.hpp"
#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/forwarding_robot.hpp"
#include "aecal/core/steady_clock.hpp"
#include "aecal/serial_ae/serial_ae_sensor.hpp"
#include "aecal/sim_servers/pty_ae_server.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/sim_servers/ur_servers.hpp"
#include "aecal/ur/ur_robot.hpp"

namespace fs = std::filesystem;
using namespace aecal;

namespace {

enum class Mode { StopAndGo, SweepDefaultLatency, SweepLatencyFrameOff, SweepPoseAfter };

const char* modeName(Mode m) {
  switch (m) {
    case Mode::StopAndGo:
      return "stop and go (before)";
    case Mode::SweepDefaultLatency:
      return "sweep, poseAt, default latency";
    case Mode::SweepLatencyFrameOff:
      return "sweep, poseAt, latency one frame too long";
    case Mode::SweepPoseAfter:
      return "sweep, pose read after the frame";
  }
  return "";
}

/// A robot without a stamped stream: the sweep reads the pose after each frame.
class NoStamps final : public ForwardingRobot {
 public:
  using ForwardingRobot::ForwardingRobot;
  std::optional<Eigen::Isometry3d> poseAt(double) override { return std::nullopt; }
};

struct RunStats {
  bool completed = false;
  std::string status;
  double per_obs_s = 0, moves = 0, reads = 0, mean_mm = 0, max_mm = 0, signed_mm = 0, wall_s = 0;
};
/// The fields a row gives as the mean over its seeds (max_mm is the largest).
constexpr double RunStats::*kMeanOverSeeds[] = {&RunStats::per_obs_s, &RunStats::moves,
                                                &RunStats::reads,     &RunStats::mean_mm,
                                                &RunStats::signed_mm, &RunStats::wall_s};

RunStats runOnce(Mode mode, std::uint64_t seed, double time_scale, const Protocol& protocol,
                 const fs::path& journal_path) {
  sim::SimConfig cfg;
  cfg.seed = seed;
  sim_servers::SimControllerOptions co;
  co.time_scale = time_scale;
  co.unlock_delay_s = 0.0;
  sim_servers::SimController controller(cfg, co);
  sim_servers::UrServers servers(controller);
  sim_servers::PtyAeServerOptions po;
  const double frame_period_s = cfg.ae.frame_period_s;
  po.frame_rate_hz = time_scale / frame_period_s;  // one line per simulated frame
  sim_servers::PtyAeServer pty(sim_servers::simAeSource(controller), po);
  pty.start();

  ur::UrRobotOptions ro;
  ro.rtde_port = servers.rtdePort();
  ro.secondary_port = servers.secondaryPort();
  ro.dashboard_port = servers.dashboardPort();
  ur::UrRobot ur_robot(ro);
  NoStamps no_stamps(ur_robot);
  Robot& robot = mode == Mode::SweepPoseAfter ? static_cast<Robot&>(no_stamps) : ur_robot;
  serial_ae::SerialAeOptions ao;
  ao.device = pty.devicePath();
  serial_ae::SerialAeSensor ae(ao);
  SteadyClock clock;

  collect::CollectOptions opt;
  opt.applyStrategyPreset();
  // The same switches as bench_collect (docs/benchmarks.md "Collection").
  if (std::getenv("AECAL_BENCH_GREEDY_ORDER")) opt.shortest_tour = false;
  if (std::getenv("AECAL_BENCH_NO_BLEND")) opt.blend_approach = false;
  if (mode == Mode::StopAndGo) opt.search.fast_sweep = false;
  // The default latency plus one frame period (of wall time): a mis-set --ae-latency.
  if (mode == Mode::SweepLatencyFrameOff)
    opt.ae_latency_s = collect::defaultAeLatencyS(opt.ae_line_s, frame_period_s / time_scale) +
                       frame_period_s / time_scale;
  Teach teach;
  {
    std::lock_guard lk(controller.worldMutex());
    opt.probe = controller.world().localisingProbe();
    teach = controller.world().teach();
  }
  const aecal::benchmarks::RunJournal journal(journal_path);
  collect::JournalWriter jw =
      collect::JournalWriter::create(journal.path, protocol, teach, opt.probe, opt.strategy, {});
  collect::Collector c(robot, ae, clock, protocol, teach, opt, jw);
  const auto wall0 = std::chrono::steady_clock::now();
  const collect::CollectReport rep = c.run();
  RunStats s;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  s.completed = rep.status == collect::Status::Completed;
  s.status = std::string(collect::toString(rep.status)) + ": " + rep.message;
  const auto costs = c.costs();
  const double n = std::max<double>(1.0, static_cast<double>(costs.size()));
  for (const auto& k : costs) {
    s.per_obs_s += (k.approach_s + k.duration_s) * time_scale / n;
    s.moves += k.moves / n;
    s.reads += k.reads / n;
  }
  std::lock_guard lk(controller.worldMutex());
  const sim::World& w = controller.world();
  const auto obs = c.observations();
  for (const Observation& ob : obs) {
    const double y = ((ob.base_T_tool * w.trueToolTImage()).inverse() * w.trueAeBase()).y();
    s.mean_mm += std::abs(y) / static_cast<double>(obs.size());
    s.signed_mm += y / static_cast<double>(obs.size());
    s.max_mm = std::max(s.max_mm, std::abs(y));
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 3;
  double time_scale = 2.0;
  std::string protocol_name = "quick";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string o = argv[i];
    if (o == "--seeds") seeds = std::atoi(argv[i + 1]);
    if (o == "--time-scale") time_scale = std::atof(argv[i + 1]);
    if (o == "--protocol") protocol_name = argv[i + 1];
  }
  const Protocol protocol = protocol_name == "full" ? fullProtocol() : quickProtocol();
  const fs::path journal = fs::temp_directory_path() / "bench_collect_ur.jsonl";
  fmt::print(
      "Collection through UrRobot + the serial AE adapter on the simulator's servers, protocol "
      "{} ({} targets), time x{}, seeds 1-{}; simulated s per protocol observation.\n\n",
      protocol.name, protocol.targets.size(), time_scale, seeds);
  fmt::print(
      "| mode | s/obs | moves/search | TC reads/search | mid-plane error mean / max [mm] | mean "
      "signed y [mm] | completed | wall s/run |\n| --- | --- | --- | --- | --- | --- | --- | --- "
      "|\n");
  for (Mode mode : {Mode::StopAndGo, Mode::SweepDefaultLatency, Mode::SweepLatencyFrameOff,
                    Mode::SweepPoseAfter}) {
    RunStats agg;
    int completed = 0;
    for (int seed = 1; seed <= seeds; ++seed) {
      const RunStats s = runOnce(mode, static_cast<std::uint64_t>(seed), time_scale, protocol,
                                 journal);
      if (!s.completed) fmt::print(stderr, "{} seed {}: {}\n", modeName(mode), seed, s.status);
      completed += s.completed ? 1 : 0;
      for (double RunStats::*mean : kMeanOverSeeds) agg.*mean += s.*mean / seeds;
      agg.max_mm = std::max(agg.max_mm, s.max_mm);
    }
    fmt::print("| {} | {:.2f} | {:.1f} | {:.1f} | {:.3f} / {:.3f} | {:+.3f} | {}/{} | {:.1f} |\n",
               modeName(mode), agg.per_obs_s, agg.moves, agg.reads, agg.mean_mm, agg.max_mm,
               agg.signed_mm, completed, seeds, agg.wall_s);
  }
  return 0;
}
