#pragma once
// What an `aecal collect` run is given before it starts, from its command line or the journal
// it resumes: the files checked, the bench built (aecal::bench), the teach, the probe and its
// speed of sound, the protocol, the options. Header-only (the CLI's CMake globs only
// cmd_*.cpp); included by cmd_collect.cpp. Guide: docs/collect.md.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "aecal/bench/sim_config_file.hpp"
#include "aecal/bench/world.hpp"
#include "aecal/collect/adaptive.hpp"
#include "aecal/collect/session.hpp"
#include "aecal/core/error.hpp"
#include "aecal/io/protocol_io.hpp"
#include "aecal/io/teach_io.hpp"
#include "aecal/sim/world.hpp"
#include "collect_files.hpp"
#include "collect_options.hpp"

namespace aecal::cli {

namespace bench = aecal::bench;
namespace collect = aecal::collect;

/// Everything a run needs before it starts (collect_files.hpp's checkTargets fills new_skips).
struct PreparedRun {
  bool manual = false;  ///< manual mode (--manual, or resuming a manual journal)
  std::optional<collect::JournalContents> contents;  ///< set when resuming
  std::unique_ptr<bench::CollectWorld> world;
  collect::Teach teach;
  collect::CollectOptions opt;
  aecal::Protocol protocol;
  std::filesystem::path journal_path;
  std::filesystem::path dataset_path;
  nlohmann::json context_extra = nlohmann::json::object();  ///< added to the journal's context
  std::vector<int> new_skips;  ///< --skip-target: protocol indices to journal as "skip"
};

/// The adaptive protocol (--protocol adaptive): its options from the journal when resuming (so
/// the run ends by the rule it started with), overridden by --target-sigma / --budget.
inline void planAdaptive(const CollectArgs& a, PreparedRun& r) {
  collect::AdaptiveOptions ao = r.contents
                                    ? collect::adaptiveOptionsFromContext(r.contents->context)
                                    : collect::AdaptiveOptions{};
  if (a.target_sigma_mm) ao.target_corner_sigma_mm = *a.target_sigma_mm;
  if (a.budget) ao.budget = *a.budget;
  const collect::AdaptivePlan plan = collect::planAdaptiveRun(
      ao, r.contents ? &r.contents->protocol : nullptr, "--protocol adaptive");
  if (!r.contents) r.protocol = plan.bootstrap;
  r.opt.target_source = plan.source;
  r.context_extra["adaptive"] = collect::adaptiveContext(ao);
}

/// The simulator or the real devices, from the command line or (resuming) the journal.
inline std::unique_ptr<bench::CollectWorld> makeWorld(
    const CollectArgs& a, const collect::JournalContents* contents,
    const std::optional<aecal::io::TeachFile>& teach) {
  if (a.hardwareRequested() || (contents && contents->context.value("world", "") == "hardware")) {
    const bench::Sourced<aecal::ProbeGeometry> probe = bench::hardwareProbe(
        contents, teach ? teach->probe : std::nullopt, teach.has_value(), a.teach);
    if (!a.quiet)
      fmt::print(stderr,
                 "aecal collect: probe {} elements, {:g} mm aperture, {:g} MHz AE receiver, {:g} "
                 "mm depth ({})\n",
                 probe.value.element_count, probe.value.aperture_mm,
                 probe.value.sampling_rate_hz / 1e6, probe.value.depth_mm, probe.source);
    return bench::makeHardwareWorld(
        contents ? bench::endpointsFromContext(contents->context, a.hardware, a.baud_given)
                 : a.hardware,
        probe.value);
  }
  // The simulator's own tracker (--tracker sim, or a journal that had it).
  const bool sim_tracker =
      contents ? contents->context.value("tracker", "") == "sim" : a.hardware.tracker == "sim";
  if (!contents && !a.hardware.tracker.empty() && !sim_tracker)
    throw aecal::InvalidArgument(fmt::format(
        "--tracker {}: on the simulator the tracker is the simulated one, --tracker sim; a real "
        "tracker (PlusServer) goes with a real arm (--robot HOST --ae DEVICE)",
        a.hardware.tracker));
  if (!contents && sim_tracker && a.hardware.tracker_tool != "ProbeToTracker")
    throw aecal::InvalidArgument(fmt::format(
        "--tracker-tool {}: the simulator's tracker streams one tool, ProbeToTracker",
        a.hardware.tracker_tool));
  aecal::sim::SimConfig config;
  if (contents && contents->context.contains("sim_config"))
    config = bench::simConfigFromJournal(contents->context.at("sim_config"), a.resume);
  if (!contents && !a.sim_config.empty())
    config = bench::readSimConfig(a.sim_config, "--sim CONFIG");
  if (!contents && a.seed) config.seed = *a.seed;
  return bench::makeSimWorld(config, sim_tracker);
}

/// --sos, or the water temperature's (said on stderr).
inline double chooseSos(const CollectArgs& a, const bench::CollectWorld* world) {
  const auto sos = bench::chooseSosMPerS(a.sos_m_per_s, a.water_temperature_c, world);
  if (!a.quiet && !sos.source.empty())
    fmt::print(stderr, "aecal collect: speed of sound {:.1f} m/s {}\n", sos.value, sos.source);
  return sos.value;
}

inline PreparedRun prepareRun(const CollectArgs& a, bool sim_requested) {
  if (a.hardwareRequested() && sim_requested)
    throw aecal::InvalidArgument("--sim and --robot/--ae are exclusive: choose one world");
  PreparedRun r;
  const bool resuming = !a.resume.empty();
  if (!resuming && !a.skip_targets.empty())
    throw aecal::InvalidArgument(
        "--skip-target belongs to --resume: it gives up on a target of a paused run");
  if (resuming) {
    r.contents = collect::readJournal(a.resume);
    if (!r.contents->warning.empty())
      fmt::print(stderr, "aecal: warning: {}\n", r.contents->warning);
  } else if (a.protocol.empty() && !a.manual) {
    throw CLI::RequiredError("--protocol");
  }
  // Every output checked before anything connects or moves (docs/cli.md "Output files").
  const CollectFiles files = collectFiles(a);
  checkCollectFiles(files);
  r.journal_path = files.journal;
  r.dataset_path = files.dataset;
  const collect::JournalContents* contents = r.contents ? &*r.contents : nullptr;
  if (contents && contents->ended) {
    if (!a.skip_targets.empty())
      throw aecal::InvalidArgument("--skip-target: the journal's protocol is already complete");
    fmt::print(stderr,
               "aecal collect: the journal {} is complete ({} observations); nothing to collect "
               "and the journal is left as it is; solving from it\n",
               r.journal_path.string(), contents->observations.size());
  }
  const bool manual_journal = contents && contents->strategy == collect::kManualStrategy;
  if (resuming && a.manual && !manual_journal)
    throw aecal::InvalidArgument(fmt::format(
        "--manual --resume {}: that journal is an automatic run (strategy '{}'); resume it "
        "without --manual",
        a.resume, contents->strategy));
  r.manual = a.manual || manual_journal;
  if (r.manual && !a.hardware.tracker.empty())
    throw aecal::InvalidArgument(
        "--tracker records the marker in automatic collections; --manual does not record it");
  // The teach file (not when resuming: the journal has the teach and the probe), read and what
  // the user must supply for hardware checked before connecting to anything.
  std::optional<aecal::io::TeachFile> teach_file;
  if (!a.teach.empty() && !resuming) teach_file = aecal::io::readTeach(a.teach);
  const std::optional<aecal::Teach> taught =
      teach_file ? std::optional<aecal::Teach>(*teach_file) : std::nullopt;
  if (a.hardwareRequested() && !resuming) {
    if (!teach_file && !r.manual) (void)bench::chooseTeach(nullptr, nullptr, taught);
    if (!a.sos_m_per_s && !a.water_temperature_c) (void)chooseSos(a, nullptr);
  }
  r.world = makeWorld(a, contents, teach_file);
  // Manual mode on hardware needs no teach (the user places every pose); its journal keeps a
  // default one.
  const bool need_teach = !(r.manual && a.teach.empty() && r.world->simWorld() == nullptr);
  if (need_teach || contents) r.teach = bench::chooseTeach(r.world.get(), contents, taught);
  if (need_teach) {
    try {
      (void)collect::estimateFromTeach(r.teach);
    } catch (const aecal::InvalidArgument& e) {
      throw aecal::InvalidArgument(fmt::format(
          "the taught poses{} cannot give an initial X: {}; teach again ('aecal teach')",
          a.teach.empty() ? std::string() : " in '" + a.teach + "'", e.what()));
    }
  }
  r.opt.strategy =
      resuming ? contents->strategy : (r.manual ? collect::kManualStrategy : a.strategy);
  if (!r.manual) r.opt.applyStrategyPreset();
  if (a.sweep_sd_mm) {
    if (r.manual || r.opt.strategy != "fast")
      throw aecal::InvalidArgument(fmt::format(
          "--sweep-sd-mm belongs to the fast search's sweep; this run's strategy is '{}'",
          r.opt.strategy));
    if (!(*a.sweep_sd_mm <= 1.0))
      throw aecal::InvalidArgument(fmt::format(
          "--sweep-sd-mm {}: give the peak fit's deviation in mm, e.g. 0.03 (at most 1 mm: the "
          "beam is about 1 mm wide)",
          *a.sweep_sd_mm));
    r.opt.search.fast_sweep_sd_mm = *a.sweep_sd_mm;
  }
  try {
    r.opt.ae_sensitivity = collect::parseSensitivityMode(a.ae_sensitivity);
  } catch (const aecal::InvalidArgument& e) {
    throw aecal::InvalidArgument(fmt::format("--ae-sensitivity: {}", e.what()));
  }
  applyAeLatency(a, *r.world, r.opt);
  r.opt.probe = resuming ? contents->probe : r.world->probe();
  if (!resuming) r.opt.probe.sos_m_per_s = chooseSos(a, r.world.get());
  if (!a.workspace.empty()) {
    if (a.workspace.size() != 6)
      throw aecal::InvalidArgument(
          fmt::format("--workspace needs 6 numbers xmin,ymin,zmin,xmax,ymax,zmax [mm], got {}",
                      a.workspace.size()));
    r.opt.safety.box_min_base = Eigen::Vector3d(a.workspace[0], a.workspace[1], a.workspace[2]);
    r.opt.safety.box_max_base = Eigen::Vector3d(a.workspace[3], a.workspace[4], a.workspace[5]);
    r.opt.safety.validate();
  }
  if (resuming)
    r.protocol = contents->protocol;
  else if (!r.manual && a.protocol != "adaptive")
    r.protocol = aecal::io::resolveProtocol(a.protocol);
  if (!r.manual && (resuming ? r.protocol.name == "adaptive" : a.protocol == "adaptive"))
    planAdaptive(a, r);
  else if (a.target_sigma_mm || a.budget)
    throw aecal::InvalidArgument("--target-sigma and --budget belong to --protocol adaptive");
  if (!r.manual && !(contents && contents->ended)) checkTargets(a, r);
  return r;
}

}  // namespace aecal::cli
