// aecal collect: the automatic calibration (paper, "Robot motion's definition") on the
// simulator (default) or real hardware: teach -> mid-plane search -> protocol targets ->
// journal -> online estimate -> solve, evaluate, write the result and the data set.
// User guide: docs/collect.md.
//
// Built only when aecal::collect, aecal::sim and aecal::io are part of the build.
#if __has_include("aecal/collect/engine.hpp") && __has_include("aecal/sim/world.hpp") && \
                                                               __has_include("aecal/io/io.hpp")

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

#include <fmt/core.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/closed_form.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/io/io.hpp"
#include "aecal/sim/config.hpp"
#include "aecal/sim/world.hpp"
#if __has_include("aecal/ceres/pipeline.hpp")
#include "aecal/ceres/pipeline.hpp"
#define AECAL_COLLECT_CLI_PIPELINE 1
#endif
#include "commands.hpp"

namespace {

namespace fs = std::filesystem;
using aecal::collect::Status;

struct CollectArgs {
  std::string sim_config;
  std::string robot_host;
  std::string ae_device;
  std::string protocol;
  std::string strategy = "fast";
  std::string journal;
  std::string resume;
  std::optional<std::uint64_t> seed;
  std::string output = "result.json";
  std::string dataset;
  std::vector<double> workspace;
  std::optional<double> sos_m_per_s;
  std::optional<double> water_temperature_c;
  bool quiet = false;
};

std::atomic<bool> g_interrupt{false};
extern "C" void onSigint(int) { g_interrupt = true; }

aecal::sim::SimConfig readSimConfig(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in)
    throw aecal::IoError(
        fmt::format("cannot open simulator config '{}'; check the path (--sim CONFIG)", file));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return nlohmann::json::parse(text).get<aecal::sim::SimConfig>();
  } catch (const nlohmann::json::parse_error& e) {
    throw aecal::ParseError(file, 0, 0, std::string("invalid JSON: ") + e.what());
  } catch (const aecal::InvalidArgument& e) {
    throw aecal::InvalidArgument(fmt::format("{}: {}", file, e.what()));
  }
}

aecal::Protocol resolveProtocol(const std::string& name_or_file) {
  if (auto named = aecal::namedProtocol(name_or_file)) return *named;
  if (!fs::exists(name_or_file))
    throw aecal::InvalidArgument(fmt::format(
        "--protocol '{}' is neither a named protocol (quick, full) nor an existing file",
        name_or_file));
  return aecal::io::readProtocol(name_or_file);
}

aecal::collect::Teach teachFrom(const aecal::sim::World& w) {
  aecal::collect::Teach t;
  t.base_T_tool_O = w.taught().base_T_tool_O;
  t.base_t_Px = w.taught().base_T_tool_Px.translation();
  t.base_t_Py = w.taught().base_T_tool_Py.translation();
  t.tool_t_image_offset = w.taught().tool_t_image_offset;
  return t;
}

/// The live progress line: one line rewritten in place on a terminal, a line per recorded
/// observation otherwise (logs stay readable).
class ProgressLine {
 public:
  explicit ProgressLine(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}
  void operator()(const aecal::collect::Progress& p) {
    if (quiet_) return;
    // Off a terminal: a line per recorded observation and per new online estimate.
    const bool changed = p.recorded != last_recorded_ || p.corner_sigma_mm != last_sigma_;
    last_recorded_ = p.recorded;
    last_sigma_ = p.corner_sigma_mm;
    if (!tty_ && !changed) return;
    std::string line =
        p.k == 0
            ? fmt::format("origin     {:<10}", aecal::collect::toString(p.phase))
            : fmt::format("obs {:>2}/{:<2} {:<10}", p.k, p.n, aecal::collect::toString(p.phase));
    line += fmt::format(" TC {:>5.1f}  elapsed {:>6.1f} s", p.tc, p.elapsed_s);
    line += p.eta_s ? fmt::format("  ETA {:>6.1f} s", *p.eta_s) : std::string("  ETA    -- ");
    line += p.corner_sigma_mm ? fmt::format("  corner sigma {:.2f} mm", *p.corner_sigma_mm)
                              : std::string("  corner sigma --");
    if (!p.label.empty()) line += "  " + p.label;
    if (tty_)
      fmt::print(stderr, "\r{:<110}", line);
    else
      fmt::print(stderr, "{}\n", line);
    printed_ = true;
  }
  void finish() {
    if (printed_ && tty_) fmt::print(stderr, "\n");
    printed_ = false;
  }

 private:
  bool quiet_, tty_;
  bool printed_ = false;
  std::size_t last_recorded_ = 0;
  std::optional<double> last_sigma_;
};

std::string fmtMatrix(const Eigen::Matrix4d& M) {
  std::string s;
  for (int r = 0; r < 4; ++r)
    s += fmt::format("  [{:>10.4f} {:>10.4f} {:>10.4f} {:>10.3f}]\n", M(r, 0), M(r, 1), M(r, 2),
                     M(r, 3));
  return s;
}

fs::path withSuffix(const fs::path& output, const std::string& suffix) {
  fs::path p = output;
  p.replace_extension();
  return fs::path(p.string() + suffix);
}

void runCollect(const CollectArgs& a, bool sim_requested) {
  if (!a.robot_host.empty() || !a.ae_device.empty()) {
    if (sim_requested)
      throw aecal::InvalidArgument("--sim and --robot/--ae are exclusive: choose one world");
#if __has_include("aecal/ur/ur_robot.hpp") && __has_include("aecal/serial_ae/serial_ae_sensor.hpp")
    throw aecal::Error(
        "real hardware (--robot HOST --ae DEVICE): the UR and AE adapters are built, but this "
        "version of 'aecal collect' does not yet read taught poses for a real arm; drive the "
        "engine from your program (aecal::collect::Collector with aecal::ur::UrRobot and "
        "aecal::serial_ae::SerialAeSensor, docs/collect.md 'Library use') or run on the "
        "simulator with --sim");
#else
    throw aecal::Error(
        "real hardware (--robot HOST --ae DEVICE) needs the aecal::ur and aecal::serial_ae "
        "adapters, which are not built into this aecal; rebuild with them (docs/hardware.md) "
        "or run on the simulator with --sim");
#endif
  }
  namespace collect = aecal::collect;
  const bool resuming = !a.resume.empty();
  std::optional<collect::JournalContents> contents;
  aecal::sim::SimConfig config;
  if (resuming) {
    contents = collect::readJournal(a.resume);
    if (!contents->warning.empty()) fmt::print(stderr, "aecal: warning: {}\n", contents->warning);
    if (contents->ended)
      fmt::print(stderr, "aecal: the journal's protocol is complete; solving from it\n");
    if (contents->context.contains("sim_config"))
      config = contents->context.at("sim_config").get<aecal::sim::SimConfig>();
  } else {
    if (a.protocol.empty()) throw CLI::RequiredError("--protocol");
    if (!a.sim_config.empty()) config = readSimConfig(a.sim_config);
    if (a.seed) config.seed = *a.seed;
  }
  aecal::sim::World world(config);

  collect::CollectOptions opt;
  opt.strategy = resuming ? contents->strategy : a.strategy;
  opt.applyStrategyPreset();
  opt.probe = world.config().probe;
  if (resuming) {
    opt.probe = contents->probe;  // localise exactly as the interrupted run did
  } else if (a.sos_m_per_s) {
    opt.probe.sos_m_per_s = *a.sos_m_per_s;
  } else {
    // The user knows the water's temperature (a thermometer in the tank): localise with the
    // speed of sound it implies, not the scanner's 1540 m/s default, which would scale z by 4 %.
    const double temperature_c = a.water_temperature_c.value_or(world.config().water.temperature_c);
    opt.probe.sos_m_per_s = aecal::waterSpeedOfSoundMPerS(temperature_c);
    if (!a.quiet)
      fmt::print(stderr,
                 "aecal collect: speed of sound {:.1f} m/s from water at {:.1f} C "
                 "(Marczak 1997; override with --sos)\n",
                 opt.probe.sos_m_per_s, temperature_c);
  }
  if (!a.workspace.empty()) {
    if (a.workspace.size() != 6)
      throw aecal::InvalidArgument(
          fmt::format("--workspace needs 6 numbers xmin,ymin,zmin,xmax,ymax,zmax [mm], got {}",
                      a.workspace.size()));
    opt.safety.box_min_base = Eigen::Vector3d(a.workspace[0], a.workspace[1], a.workspace[2]);
    opt.safety.box_max_base = Eigen::Vector3d(a.workspace[3], a.workspace[4], a.workspace[5]);
    opt.safety.validate();
  }

  const fs::path journal_path =
      resuming ? fs::path(a.resume)
               : (a.journal.empty() ? withSuffix(a.output, ".journal.jsonl") : fs::path(a.journal));
  const aecal::Protocol protocol = resuming ? contents->protocol : resolveProtocol(a.protocol);
  // Outputs may name a folder that does not exist yet ("-o demo/result.json").
  for (const fs::path& p : {journal_path, fs::path(a.output)}) {
    std::error_code ec;
    if (!p.parent_path().empty()) fs::create_directories(p.parent_path(), ec);
    if (ec) {
      throw aecal::IoError(fmt::format("cannot create folder '{}' for '{}': {}",
                                       p.parent_path().string(), p.string(), ec.message()));
    }
  }
  collect::JournalWriter journal =
      resuming ? collect::JournalWriter::resume(journal_path, *contents)
               : collect::JournalWriter::create(
                     journal_path, protocol, teachFrom(world), opt.probe, opt.strategy,
                     {{"world", "sim"}, {"sim_config", nlohmann::json(world.config())}});
  std::unique_ptr<collect::Collector> collector =
      resuming ? std::make_unique<collect::Collector>(world.robot(), world.ae(), world.clock(),
                                                      *contents, opt, journal)
               : std::make_unique<collect::Collector>(world.robot(), world.ae(), world.clock(),
                                                      protocol, teachFrom(world), opt, journal);
  for (const auto& w : collector->teachEstimate().warnings)
    fmt::print(stderr, "aecal: warning: taught frame: {}\n", w);
  if (!a.quiet)
    fmt::print(stderr, "aecal collect: {} protocol '{}' ({} targets), strategy {}, journal {}\n",
               resuming ? "resuming" : "simulated world,", protocol.name, protocol.targets.size(),
               opt.strategy, journal_path.string());

  g_interrupt = false;
  const auto previous = std::signal(SIGINT, onSigint);
  ProgressLine line(a.quiet);
  const double t0 = world.nowS();
  collect::CollectReport rep =
      collector->run(&g_interrupt, [&](const collect::Progress& p) { line(p); });
  line.finish();
  std::signal(SIGINT, previous);
  journal.close();
  if (rep.status != Status::Completed) {
    fmt::print(stderr,
               "aecal collect paused ({}): {}\n  what to do: {}\n  {} of {} observations are "
               "safe in {}; continue with:\n    aecal collect --resume {} -o {}\n",
               collect::toString(rep.status), rep.message, rep.what_to_do, rep.recorded, rep.total,
               journal_path.string(), journal_path.string(), a.output);
    throw aecal::cli::Exit{rep.status == Status::Interrupted ? aecal::cli::kInterrupted
                                                             : aecal::cli::kError};
  }
  const double sim_s = world.nowS() - t0;

  // The data set is derived from the journal, not from memory: what is on disk is the truth.
  const collect::JournalContents done = collect::readJournal(journal_path);
  aecal::Dataset dataset = collect::datasetFromJournal(done, journal_path.filename().string());
  dataset.truth = world.groundTruth();
  const fs::path dataset_path =
      a.dataset.empty() ? withSuffix(a.output, ".data.csv") : fs::path(a.dataset);
  aecal::io::writeDataset(dataset, dataset_path);

#ifdef AECAL_COLLECT_CLI_PIPELINE
  aecal::CalibrationResult result = aecal::calibrate(dataset);
#else
  aecal::CalibrationResult result = aecal::solveClosedForm(dataset.observations);
#endif
  if (!result.observability.observable) {
    fmt::print(stderr, "aecal collect: the data cannot determine X: {}\n",
               result.observability.verdict);
    throw aecal::cli::Exit{aecal::cli::kUnobservable};
  }
  const aecal::TruthErrors err =
      aecal::compareToTruth(result.tool_T_image, world.trueToolTImage(), dataset.probe);
  const Eigen::Vector3d rp = aecal::reconstructionPrecisionMm(dataset.observations, result);
  int moves = 0, reads = 0;
  double search_s = 0, approach_s = 0;
  for (const auto& o : done.observations) {
    moves += o.cost.moves;
    reads += o.cost.reads;
    search_s += o.cost.duration_s;
    approach_s += o.cost.approach_s;
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, done.observations.size()));
  nlohmann::json extra = {
      {"truth_errors",
       {{"rotation_deg", err.rotation_deg},
        {"translation_mm", err.translation_mm},
        {"corner_mm", {err.corner_mm[0], err.corner_mm[1], err.corner_mm[2], err.corner_mm[3]}}}},
      {"collection",
       {{"protocol", protocol.name},
        {"strategy", opt.strategy},
        {"observations", done.observations.size()},
        {"journal", journal_path.string()},
        {"dataset", dataset_path.string()},
        {"simulated_s_per_observation", (search_s + approach_s) / n},
        {"moves_per_search", moves / n},
        {"tc_reads_per_search", reads / n}}},
      {"provenance", dataset.provenance}};
  aecal::io::writeResult(result, a.output, extra);

  fmt::print("X = tool_T_image (image -> tooltip), mm:\n{}",
             fmtMatrix(result.tool_T_image.matrix()));
  fmt::print("solver: {} ({})\n", result.summary.solver, result.summary.termination);
  fmt::print(
      "error against the simulator's ground truth: rotation {:.3f} deg, translation "
      "{:.3f} mm, corners A-D {:.3f} {:.3f} {:.3f} {:.3f} mm\n",
      err.rotation_deg, err.translation_mm, err.corner_mm[0], err.corner_mm[1], err.corner_mm[2],
      err.corner_mm[3]);
  fmt::print("reconstruction precision (paper): RP = ({:.3f}, {:.3f}, {:.3f}) mm, norm {:.3f} mm\n",
             rp.x(), rp.y(), rp.z(), rp.norm());
  if (result.corner_sigma_mm)
    fmt::print("predicted corner 1-sigma A-D: {:.3f} {:.3f} {:.3f} {:.3f} mm\n",
               (*result.corner_sigma_mm)[0], (*result.corner_sigma_mm)[1],
               (*result.corner_sigma_mm)[2], (*result.corner_sigma_mm)[3]);
  fmt::print(
      "collection: {} observations, {:.1f} s simulated ({:.2f} s per observation; the "
      "paper's bench: ~50 s), {:.1f} moves and {:.1f} TC reads per mid-plane search\n",
      done.observations.size(), sim_s, (search_s + approach_s) / n, moves / n, reads / n);
  fmt::print("wrote {} (result), {} (data set), {} (journal)\n", a.output, dataset_path.string(),
             journal_path.string());
}

std::string footer() {
  return "Runs on the simulator unless --robot/--ae are given. The journal (default: next to\n"
         "-o, <stem>.journal.jsonl) receives every observation as it is recorded; after a pause\n"
         "(protective stop, lost connection, AE silent, AE not found, Ctrl-C) continue with\n"
         "'aecal collect --resume JOURNAL -o result.json'. Exit status: 0 done, 1 paused or an\n"
         "error (the message says what to do), 3 unobservable data, 130 Ctrl-C. Guide:\n"
         "docs/collect.md.";
}

[[maybe_unused]] const bool registered = aecal::cli::registerCommand(
    {"collect", 10, [](CLI::App& app) {
       auto a = std::make_shared<CollectArgs>();
       CLI::App* sub = app.add_subcommand(
           "collect",
           "Automatic calibration: find the AE's mid-plane, visit the protocol's poses, record\n"
           "each observation to a journal, solve and evaluate (simulator by default).");
       sub->add_option("--sim", a->sim_config,
                       "Use the simulated world (the default), optionally with a simulator "
                       "config JSON (see 'aecal simulate --print-config')")
           ->expected(0, 1);
       sub->add_option("--robot", a->robot_host, "Real UR controller host (with --ae)");
       sub->add_option("--ae", a->ae_device, "Real AE board serial device (with --robot)");
       sub->add_option("--protocol", a->protocol,
                       "Named protocol (quick: 14 targets, full: 40) or a protocol JSON file");
       sub->add_option("--strategy", a->strategy,
                       "Mid-plane search: fast (default: Gaussian beam fit) or paper (the "
                       "paper's halving steps)")
           ->check(CLI::IsMember({"fast", "paper"}))
           ->capture_default_str();
       sub->add_option(
           "--journal", a->journal,
           "Journal file to create (must not exist; default <output stem>.journal.jsonl)");
       sub->add_option("--resume", a->resume,
                       "Continue the run recorded in this journal (protocol, strategy and "
                       "world come from it)");
       sub->add_option("--seed", a->seed, "Seed of the simulated world (default: the config's, 1)");
       sub->add_option(
           "--dataset", a->dataset,
           "Data set to write (.csv + sidecar or .json; default <output stem>.data.csv)");
       sub->add_option("--workspace", a->workspace,
                       "Tooltip workspace box xmin,ymin,zmin,xmax,ymax,zmax [mm]; moves outside "
                       "are refused before sending")
           ->delimiter(',');
       sub->add_option("--sos", a->sos_m_per_s,
                       "Speed of sound for localising the AE [m/s] (default: from the water "
                       "temperature)");
       sub->add_option("--water-temp", a->water_temperature_c,
                       "Water temperature [deg C] for the speed of sound (default: the "
                       "simulated water's)");
       sub->add_flag("-q,--quiet", a->quiet, "No progress line");
       sub->add_option("-o,--output", a->output, "Result JSON to write")->capture_default_str();
       sub->footer(footer());
       sub->callback([a, sub] { runCollect(*a, sub->count("--sim") > 0); });
     }});

}  // namespace

#endif
