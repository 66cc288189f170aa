// aecal check: a quick recheck of a stored calibration and its update when it drifted (the
// paper's "quick automatic improvement/update of the previously computed transformation
// matrix"). The library is collect/check.hpp; the CLI builds the bench as `aecal collect` does,
// runs a collect::Session with the check's poses and prints the verdict. Guide: docs/collect.md
// "Rechecking a calibration".
//
// Built only when aecal::bench (collect, sim), aecal::io and aecal::report are part of the build.
#if AECAL_HAVE_BENCH && AECAL_HAVE_IO && AECAL_HAVE_REPORT

#include <atomic>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <fmt/core.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "aecal/bench/sim_config_file.hpp"
#include "aecal/bench/world.hpp"
#include "aecal/collect/check.hpp"
#include "aecal/collect/session.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/gate.hpp"
#include "aecal/core/input_file.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/io/io.hpp"
#include "aecal/io/teach_io.hpp"
#include "aecal/report/report.hpp"
#include "aecal/sim/world.hpp"
#include "collect_options.hpp"
#include "collect_report.hpp"
#include "collect_view.hpp"
#include "commands.hpp"
#include "gate_cli.hpp"
#include "result_extra.hpp"

namespace {

namespace fs = std::filesystem;
namespace bench = aecal::bench;
namespace collect = aecal::collect;
using aecal::cli::Exit;

/// Exit status of "drifted, updated, the update usable" (docs/cli.md "Exit codes").
constexpr int kDrifted = 6;

std::atomic<bool> g_interrupt{false};
extern "C" void onCheckSigint(int) { g_interrupt = true; }

struct CheckArgs {
  aecal::cli::CollectArgs dev;  ///< --sim, --seed, --robot, --ae, --teach, --sos, gate, -q, ...
  std::string calib;
  std::optional<std::size_t> poses;
  collect::CheckOptions check;
  std::vector<double> remount_sigma;
  bool sim_remount = false;
};

/// What the parent result names: its data set and its collection's journal (for the world, the
/// teach and the probe it was collected with).
struct Parent {
  aecal::CalibrationResult result;
  nlohmann::json raw;
  std::string sha256;
  std::optional<aecal::Dataset> dataset;
  std::optional<collect::JournalContents> journal;
};

/// The result's `noise_model` (docs/formats.md), which readResult leaves out: the sigmas the
/// stored covariance assumes and their dof decide what a check expects. Absent or malformed:
/// nullopt with a warning (the check then uses the stated default sigmas, conservatively).
std::optional<aecal::NoiseModelReport> noiseModelOf(const nlohmann::json& raw,
                                                    const std::string& path) {
  if (!raw.contains("noise_model")) return std::nullopt;
  const nlohmann::json& n = raw["noise_model"];
  const auto vec3 = [&](const char* key, Eigen::Vector3d* v) {
    if (!n.is_object() || !n.contains(key) || !n[key].is_array() || n[key].size() != 3)
      return false;
    for (int i = 0; i < 3; ++i) {
      if (!n[key][i].is_number()) return false;
      (*v)(i) = n[key][i].get<double>();
      if (!std::isfinite((*v)(i)) || (*v)(i) < 0) return false;
    }
    return true;
  };
  aecal::NoiseModelReport m;
  if (!n.is_object() || !n.contains("model") || !n["model"].is_string() ||
      !vec3("sigma_mm", &m.used_mm) || !vec3("stated_sigma_mm", &m.stated_mm) ||
      !vec3("dof_per_axis", &m.dof)) {
    fmt::print(stderr,
               "aecal check: warning: {}: /noise_model is not as aecal writes it (model, "
               "sigma_mm, stated_sigma_mm, dof_per_axis); the check uses the stated default "
               "sigmas\n",
               path);
    return std::nullopt;
  }
  m.model = n["model"].get<std::string>();
  m.reason = n.value("reason", "");
  m.weights_mm = m.used_mm;
  return m;
}

Parent readParent(const std::string& path) {
  Parent p;
  const std::string text = aecal::readInputFile(path, "calibration (--calib)");
  p.result = aecal::io::parseResult(text, path);
  p.raw = nlohmann::json::parse(text);
  p.result.noise_model = noiseModelOf(p.raw, path);
  p.sha256 = aecal::io::sha256Hex(text);
  if (const auto d = aecal::report::recordedDatasetPath(p.raw, path); d && fs::exists(*d)) {
    try {
      p.dataset = aecal::io::readDataset(*d);
    } catch (const aecal::Error& e) {
      fmt::print(stderr, "aecal check: warning: the data set '{}' the calibration names cannot be "
                         "read ({}); the check uses the stored covariances as independent\n",
                 d->string(), e.what());
    }
  }
  if (p.raw.contains("collection") && p.raw["collection"].is_object()) {
    const std::string j = p.raw["collection"].value("journal", "");
    for (const fs::path& cand : {fs::path(j), fs::path(path).parent_path() / fs::path(j).filename()})
      if (!j.empty() && fs::exists(cand)) {
        p.journal = collect::readJournal(cand);
        break;
      }
  }
  return p;
}

/// The world: the resumed check's, the parent collection's (same simulated world), or the
/// command line's.
std::unique_ptr<bench::CollectWorld> makeWorld(const CheckArgs& a, const Parent& parent,
                                               const collect::JournalContents* resumed,
                                               bool sim_requested) {
  const nlohmann::json* ctx = resumed ? &resumed->context
                                      : (parent.journal ? &parent.journal->context : nullptr);
  const aecal::ProbeGeometry probe = resumed ? resumed->probe
                                     : parent.dataset ? parent.dataset->probe
                                                      : aecal::ProbeGeometry{};
  if (a.dev.hardwareRequested() ||
      (!sim_requested && ctx && ctx->value("world", "") == "hardware")) {
    return bench::makeHardwareWorld(
        a.dev.hardwareRequested() || !ctx ? a.dev.hardware
                                          : bench::endpointsFromContext(*ctx, a.dev.hardware,
                                                                        a.dev.baud_given),
        probe);
  }
  // The calibration's own simulated world (its journal's config and seed) unless --sim CONFIG
  // or --seed say otherwise; a resumed check's always.
  aecal::sim::SimConfig config;
  if (!resumed && !a.dev.sim_config.empty())
    config = bench::readSimConfig(a.dev.sim_config, "--sim CONFIG");
  else if (ctx && ctx->contains("sim_config"))
    config = bench::simConfigFromJournal(ctx->at("sim_config"), resumed ? a.dev.resume : a.calib);
  if (!resumed && a.dev.seed) config.seed = *a.dev.seed;
  auto world = bench::makeSimWorld(config);
  // The check's own noise: the calibration's world, a later session (new draws).
  world->simWorld()->rng().seed(config.seed ^ 0x636865636bULL);
  const bool remount = resumed ? resumed->context.value("check", nlohmann::json::object())
                                     .value("sim_remount", false)
                               : a.sim_remount;
  if (remount) world->simWorld()->remount();
  return world;
}

void run(CheckArgs& a, bool sim_requested) {
  if (a.dev.hardwareRequested() && sim_requested)
    throw aecal::InvalidArgument("--sim and --robot/--ae are exclusive: choose one world");
  if (a.remount_sigma.size() == 2) {
    a.check.remount_sigma_mm = a.remount_sigma[0];
    a.check.remount_sigma_deg = a.remount_sigma[1];
  } else if (!a.remount_sigma.empty()) {
    throw aecal::InvalidArgument("--remount-sigma takes MM,DEG, e.g. 3,3");
  }
  std::string why;
  if (!a.check.isValid(&why)) throw aecal::InvalidArgument("aecal check: " + why);
  std::optional<collect::JournalContents> resumed;
  if (!a.dev.resume.empty()) {
    resumed = collect::readJournal(a.dev.resume);
    const nlohmann::json c = resumed->context.value("check", nlohmann::json());
    if (!c.is_object() || c.value("format", "") != collect::kCheckContextFormat)
      throw aecal::InvalidArgument(fmt::format(
          "--resume {}: that journal is not a check's (no context.check); resume a collection "
          "with 'aecal collect --resume'",
          a.dev.resume));
    if (a.calib.empty()) a.calib = c.value("calib", "");
    if (a.dev.output == "check/result.json" && c.contains("output"))
      a.dev.output = c.value("output", a.dev.output);
  }
  if (a.calib.empty()) throw CLI::RequiredError("--calib");
  const Parent parent = readParent(a.calib);
  const collect::CheckPrior prior =
      collect::checkPrior(parent.result, parent.dataset ? &*parent.dataset : nullptr);
  if (a.sim_remount && a.dev.hardwareRequested())
    throw aecal::InvalidArgument("--sim-remount moves the simulated probe: it needs --sim");

  // Files: the outputs never over an input (docs/cli.md "Output files").
  const fs::path out = a.dev.output;
  fs::path stem = out;
  stem.replace_extension();
  const fs::path journal = resumed ? fs::path(a.dev.resume)
                           : a.dev.journal.empty() ? fs::path(stem.string() + ".journal.jsonl")
                                                   : fs::path(a.dev.journal);
  const fs::path data_path =
      a.dev.dataset.empty() ? fs::path(stem.string() + ".data.csv") : fs::path(a.dev.dataset);
  {
    aecal::io::CommandFiles files;
    files.input(a.calib, "the calibration (--calib)");
    files.output(out, "the updated calibration (-o)");
    files.datasetOutput(data_path, "the check's data set");
    files.journal(journal, "the check's journal");
    files.check();
  }
  if (!resumed && fs::exists(journal))
    throw aecal::IoError(fmt::format(
        "the check's journal '{}' already exists (a previous check's): resume it with 'aecal "
        "check --resume {}', or choose another -o or --journal",
        journal.string(), journal.string()));
  std::error_code ec;
  if (out.has_parent_path()) fs::create_directories(out.parent_path(), ec);

  std::unique_ptr<bench::CollectWorld> world =
      makeWorld(a, parent, resumed ? &*resumed : nullptr, sim_requested);
  // The calibration's journal gives the teach and the speed of sound when it was collected in
  // the same kind of world (a simulator check of a bench calibration uses the simulator's).
  const collect::JournalContents* same_world =
      parent.journal && parent.journal->context.value("world", "") ==
                            (world->simWorld() ? "sim" : "hardware")
          ? &*parent.journal
          : nullptr;
  collect::CollectOptions opt;
  opt.applyStrategyPreset();
  aecal::cli::applyAeLatency(a.dev, *world, opt);
  opt.probe = resumed ? resumed->probe : world->probe();
  if (!resumed) {
    if (same_world && !a.dev.sos_m_per_s && !a.dev.water_temperature_c)
      opt.probe.sos_m_per_s = same_world->probe.sos_m_per_s;
    else
      opt.probe.sos_m_per_s =
          bench::chooseSosMPerS(a.dev.sos_m_per_s, a.dev.water_temperature_c, world.get()).value;
  }
  const collect::SessionDevices devices{world->robot(), world->ae(), world->clock()};
  const aecal::GateCriteria gate = a.dev.gate;
  std::optional<collect::Session> session;
  std::size_t poses = 0;
  if (resumed) {
    poses = resumed->protocol.targets.size();
    session.emplace(collect::Session::resume(journal, *resumed, devices,
                                             collect::checkCollectOptions(opt)));
  } else {
    std::optional<aecal::io::TeachFile> teach_file;
    if (!a.dev.teach.empty()) teach_file = aecal::io::readTeach(a.dev.teach);
    const aecal::Teach teach =
        teach_file ? aecal::Teach(*teach_file)
                   : bench::chooseTeach(world.get(), same_world, std::nullopt);
    const collect::CheckPlan plan = collect::planCheck(prior, teach, a.check, a.poses);
    poses = plan.poses;
    if (!a.dev.quiet) fmt::print(stderr, "aecal check: {}\n", plan.reason);
    nlohmann::json context = world->context();
    context["check"] = {{"format", collect::kCheckContextFormat},
                        {"calib", a.calib},
                        {"calib_sha256", parent.sha256},
                        {"output", out.string()},
                        {"poses", plan.poses},
                        {"sim_remount", a.sim_remount}};
    session.emplace(collect::Session::start(journal, devices, plan.protocol, plan.teach,
                                            collect::checkCollectOptions(opt), context));
  }
  if (!a.dev.quiet)
    fmt::print(stderr, "aecal check: {} {}, {} poses + the origin, journal {}\n",
               resumed ? "resuming in" : "in", world->description(), poses, journal.string());
  g_interrupt = false;
  const auto previous = std::signal(SIGINT, onCheckSigint);
  aecal::cli::ProgressLine line(a.dev.quiet, world->simWorld() != nullptr);
  const collect::CheckRun r = collect::runCheck(*session, prior, a.check, gate, &g_interrupt,
                                                [&](const collect::Progress& p) { line(p); });
  line.finish();
  std::signal(SIGINT, previous);
  if (!r.outcome) {
    const collect::CollectReport& rep = r.session.report;
    fmt::print(stderr,
               "aecal check paused ({}): {}\n  what to do: {}\n  {} of {} observations are safe "
               "in {}; when that is done, run:\n    aecal check --resume {}\n",
               collect::toString(rep.status), rep.message, rep.what_to_do, rep.recorded,
               rep.total, journal.string(), journal.string());
    throw Exit{rep.status == collect::Status::Interrupted ? aecal::cli::kInterrupted
                                                          : aecal::cli::kError};
  }
  // The check's data set: what the test and the update used, the origin alignment first (a
  // collection's data set leaves the origin out; here it is an observation like the others).
  aecal::Dataset data = r.session.dataset;
  data.observations = r.observations;
  data.provenance = "aecal check of " + a.calib + " (journal " + journal.filename().string() + ")";
  data.truth = world->truth();
  aecal::io::writeDataset(data, data_path);
  const collect::CheckOutcome& o = *r.outcome;
  fmt::print("check: {}\n", o.message);
  const auto truth = world->truth();
  if (truth) {
    const aecal::TruthErrors e =
        aecal::compareToTruth(prior.tool_T_image, truth->tool_T_image, prior.probe);
    fmt::print("the stored X against the simulator's truth now: largest corner {:.3f} mm\n",
               e.corner_mm.maxCoeff());
  }
  fmt::print("check: {} observations, {:.1f} s{}; wrote {} (data set), {} (journal)\n",
             r.observations.size(), r.session.run_s, world->simWorld() ? " simulated" : "",
             data_path.string(), journal.string());
  if (o.verdict == collect::CheckVerdict::StillValid) throw Exit{aecal::cli::kOk};
  if (o.verdict == collect::CheckVerdict::CannotTell) throw Exit{aecal::cli::kUnobservable};
  if (!o.updated) throw Exit{aecal::cli::kTooUncertain};  // drifted, but not as a remount
  aecal::CalibrationResult updated = *o.updated;
  updated.input_sha256 = aecal::io::datasetSha256(data_path);
  nlohmann::json extra = {
      {"parent",
       {{"file", a.calib},
        {"sha256", parent.sha256},
        {"input_sha256", parent.result.input_sha256}}},
      {"check",
       {{"verdict", collect::toString(o.verdict)},
        {"statistic", o.test.statistic},
        {"k", o.test.k},
        {"noise_dof", o.test.dof},
        {"threshold", o.test.threshold},
        {"alpha", a.check.alpha},
        {"p_value", o.test.p_value},
        {"power", o.test.power},
        {"detect_mm", a.check.detect_mm},
        {"observations", r.observations.size()}}},
      {"collection",
       aecal::cli::collectionJson(truth.has_value(), "check", opt.strategy,
                                  data.observations.size(), journal, data_path, r.session.stats)},
      {"provenance", "aecal check of " + a.calib}};
  if (truth) {
    const aecal::TruthErrors e =
        aecal::compareToTruth(updated.tool_T_image, truth->tool_T_image, prior.probe);
    extra["truth_errors"] = aecal::cli::truthErrorsJson(e);
    fmt::print("the updated X against the simulator's truth: largest corner {:.3f} mm\n",
               e.corner_mm.maxCoeff());
  }
  aecal::io::writeResult(updated, out, extra);
  const aecal::GateVerdict v = aecal::applyGate(updated);
  aecal::cli::printGateVerdict(stdout, v);
  fmt::print("updated X = tool_T_image (image -> tooltip), mm:\n{}",
             aecal::cli::fmtMatrix(updated.tool_T_image.matrix()));
  fmt::print("wrote {} (the updated calibration; parent {})\n", out.string(), a.calib);
  aecal::cli::exitIfNotUsable(stdout, v, out.string());
  throw Exit{kDrifted};
}

[[maybe_unused]] const bool registered = aecal::cli::registerSubcommand<CheckArgs>(
    "check", 15,
    "Recheck a calibration: visit a few poses, compare where the AE appears with where\n"
    "the stored X and P put it, say 'still valid', 'drifted' (then write an update) or\n"
    "'cannot tell' (simulator by default).",
    [](CLI::App* sub, const std::shared_ptr<CheckArgs>& a) {
      a->dev.output = "check/result.json";
      sub->add_option("--calib", a->calib,
                      "REQUIRED (unless --resume): the calibration to check (a result JSON from "
                      "'aecal collect' or 'aecal solve'); its data set and journal, when found, "
                      "give the X-P correlation, the world, the teach and the probe")
          ->type_name("RESULT.json");
      sub->add_option("--poses", a->poses,
                      "Poses to visit besides the origin (1-14; default: the fewest whose "
                      "predicted power reaches --power, from the stored covariance)");
      sub->add_option("--alpha", a->check.alpha,
                      "False-alarm rate: P('drifted') on an unchanged probe")
          ->capture_default_str();
      sub->add_option("--power", a->check.power,
                      "'still valid' needs at least this probability of detecting a --detect "
                      "remount; below it the verdict is 'cannot tell'")
          ->capture_default_str();
      sub->add_option("--detect", a->check.detect_mm,
                      "The remount to detect: one that moves the image corners by this much, "
                      "RMS [mm]")
          ->capture_default_str();
      sub->add_option("--remount-sigma", a->remount_sigma,
                      "Update's prior on a remount, 1-sigma per axis MM,DEG (default 3,3)")
          ->delimiter(',');
      sub->add_flag("--sim-remount", a->sim_remount,
                    "Simulator only: remount the simulated probe (World::remount: 1-3 mm and "
                    "1 deg) before the check, to see a drift found and updated");
      sub->add_option("--sim", a->dev.sim_config,
                      "Simulated world (the default): the calibration's own (from its journal), "
                      "or this simulator config JSON")
          ->expected(0, 1);
      sub->add_option("--seed", a->dev.seed,
                      "Seed of the simulated world when the calibration's journal is not found");
      aecal::cli::addHardwareOptions(sub, a->dev);
      aecal::cli::addGateOptions(sub, a->dev.gate);
      sub->add_option("--sos", a->dev.sos_m_per_s,
                      "Speed of sound [m/s] (default: the calibration's journal's)");
      sub->add_option("--water-temp", a->dev.water_temperature_c,
                      "Water temperature [deg C] for the speed of sound");
      sub->add_option("--journal", a->dev.journal,
                      "Journal to create (default <output stem>.journal.jsonl)");
      sub->add_option("--resume", a->dev.resume,
                      "Continue the check recorded in this journal (calibration, poses and "
                      "world come from it)");
      sub->add_option("--dataset", a->dev.dataset,
                      "The check's data set (default <output stem>.data.csv)");
      sub->add_flag("-q,--quiet", a->dev.quiet, "No progress line");
      sub->add_option("-o,--output", a->dev.output,
                      "The updated calibration, written when the check finds a drift")
          ->capture_default_str();
      sub->footer(
          "Exit status: 0 still valid; 6 drifted: the update is written (-o) and usable; 5\n"
          "drifted, no usable update (the gate refuses it, or a remount does not explain the\n"
          "change: the AE or the tank moved; collect again); 3 cannot tell (too few or too\n"
          "weak poses: --poses); 1 an error or a pause (resume with --resume JOURNAL); 130\n"
          "Ctrl-C. The AE and the tank must be where they were for the calibration.\n"
          "Guide: docs/collect.md \"Rechecking a calibration\".\n"
          "Example: aecal collect --sim --protocol quick -o run/result.json\n"
          "         aecal check --calib run/result.json -o check/result.json");
      sub->callback([a, sub] {
        a->dev.baud_given = sub->count("--baud") > 0;
        run(*a, sub->count("--sim") > 0);
      });
    });

}  // namespace

#endif
