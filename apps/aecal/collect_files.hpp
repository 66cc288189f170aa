#pragma once
// The files of an `aecal collect` run, checked before anything connects or moves, and the
// resume command a pause prints. Header-only (the CLI's CMake globs only cmd_*.cpp); included by
// cmd_collect.cpp. Policy: docs/cli.md "Output files"; journal: docs/collect.md.

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/core.h>

#include "aecal/collect/planner.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/io/output.hpp"

namespace aecal::cli {

/// What a collection reads and writes.
struct CollectFiles {
  std::filesystem::path result;   ///< -o
  std::filesystem::path dataset;  ///< --dataset, or <stem>.data.csv
  std::filesystem::path journal;  ///< created (--journal, <stem>.journal.jsonl) or resumed
  /// With a tracker, the result in the marker's frame (markerResultPath); empty otherwise.
  std::filesystem::path marker_result;
  bool resuming = false;
  std::vector<std::pair<std::filesystem::path, std::string>> inputs;  ///< path, role
};

/// Refuses, before the world is built: an output onto an input, the journal or another output
/// (CSV sidecars included); a data-set name that is neither .csv nor .json; an existing journal
/// for a new run; an output whose folder cannot be made or written. Creates the folders.
inline void checkCollectFiles(const CollectFiles& f) {
  namespace fs = std::filesystem;
  if (io::isStandardOutput(f.result))
    throw InvalidArgument(
        "collect -o -: a collection writes its data set and journal next to the result; give "
        "a file name (print it afterwards with 'cat')");
  io::CommandFiles files;
  for (const auto& [path, role] : f.inputs) files.input(path, role);
  files.journal(f.journal, f.resuming ? "the journal (--resume)" : "the journal (--journal)");
  files.output(f.result, "the result (-o)");
  if (!f.marker_result.empty()) files.output(f.marker_result, "the marker-frame result");
  files.datasetOutput(f.dataset, "the data set (--dataset)");  // also checks the extension
  files.check();
  std::vector<std::pair<fs::path, std::string>> outputs = {{f.result, "the result (-o)"}};
  if (!f.marker_result.empty()) outputs.emplace_back(f.marker_result, "the marker-frame result");
  for (const fs::path& p : io::datasetFiles(f.dataset))
    outputs.emplace_back(p, "the data set (--dataset)");
  if (!f.resuming) {
    std::error_code ec;
    if (fs::exists(fs::symlink_status(f.journal, ec)))
      throw IoError(fmt::format(
          "journal '{}' already exists (a previous run's): continue it with --resume {}, or choose "
          "another --journal or -o; nothing was done",
          f.journal.string(), f.journal.string()));
    outputs.emplace_back(f.journal, "the journal (--journal)");
  }
  for (const auto& [path, role] : outputs) {
    std::error_code ec;
    if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
    if (ec)
      throw IoError(fmt::format("{}: cannot create folder '{}' for '{}': {}; nothing was done",
                                role, path.parent_path().string(), path.string(), ec.message()));
    io::checkOutputWritable(path, role);
  }
}

/// `word` as one shell word (single quotes when it holds anything but safe characters).
inline std::string shellWord(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                              "0123456789_./:=,+-@%") == std::string::npos)
    return word;
  std::string q = "'";
  for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// How the user started aecal (argv[0] from /proc/self/cmdline) when it names a path, so the
/// printed command runs as printed from the same folder; else "aecal" (found on PATH).
inline std::string programName() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string argv0;
  std::getline(in, argv0, '\0');
  return argv0.find('/') == std::string::npos ? std::string("aecal") : argv0;
}

/// The words after `aecal collect --resume JOURNAL -o RESULT` that this run needs again.
using ResumeExtra = std::vector<std::string>;

/// The command that continues the run, quoted for a POSIX shell.
inline std::string resumeCommand(const std::filesystem::path& journal,
                                 const std::filesystem::path& result, const ResumeExtra& extra) {
  std::string cmd = shellWord(programName()) + " collect --resume " + shellWord(journal.string()) +
                    " -o " + shellWord(result.string());
  for (const std::string& w : extra) cmd += " " + shellWord(w);
  return cmd;
}

/// Refuses a protocol with a target the safety limits forbid reaching (a rotation larger
/// than one move may make), when it is read: no run could record it. On resume the message
/// says how to go on without it.
inline void checkReachable(const Protocol& protocol, double max_move_rad, bool reorder,
                           const std::vector<int>& skipped, const std::string& source,
                           const std::string& resume_command) {
  const std::vector<collect::UnreachableTarget> bad =
      collect::unreachableTargets(protocol, max_move_rad, reorder, skipped);
  if (bad.empty()) return;
  const collect::UnreachableTarget& b = bad.front();
  const ProtocolTarget& t = protocol.targets[b.index];
  std::string msg = fmt::format(
      "{}: target {}{} needs a rotation of {:.1f} deg in one move from {}, but one move may "
      "rotate at most {:.1f} deg (the safety limit), so every try would be refused{}. Nothing "
      "moved. ",
      source, b.index + 1, t.label.empty() ? std::string() : " (" + t.label + ")",
      b.step_rad * 180.0 / M_PI, b.from, max_move_rad * 180.0 / M_PI,
      bad.size() > 1 ? fmt::format(" ({} such targets)", bad.size()) : std::string());
  if (resume_command.empty()) {
    msg += "Change the protocol: split the rotation with targets in between, or remove it";
  } else {
    std::string list;
    for (const auto& u : bad) list += fmt::format(" --skip-target {}", u.index + 1);
    msg +=
        fmt::format("Go on without it (recorded in the journal):\n    {}{}", resume_command, list);
  }
  throw InvalidArgument(msg);
}

/// `output` with its extension replaced by `suffix` ("run/result.json" -> "run/result" +
/// ".journal.jsonl").
inline std::filesystem::path withSuffix(const std::filesystem::path& output,
                                        const std::string& suffix) {
  std::filesystem::path p = output;
  p.replace_extension();
  return std::filesystem::path(p.string() + suffix);
}

/// Where a collection with a tracker writes X in the marker's frame, beside the result:
/// "run/result.json" -> "run/result.marker.json" (docs/collect.md "Tracked marker").
inline std::filesystem::path markerResultPath(const std::filesystem::path& output) {
  return withSuffix(output, ".marker.json");
}

// The helpers below take cmd_collect.cpp's CollectArgs and PreparedRun (template parameters
// keep those in the one file that fills them).

/// The words the resume command needs besides --resume and -o: what this run was told that
/// the journal does not keep (the data set's name, the workspace box) or overrides.
template <class CollectArgs>
ResumeExtra resumeExtra(const CollectArgs& a) {
  ResumeExtra w;
  if (!a.dataset.empty()) w.insert(w.end(), {"--dataset", a.dataset});
  if (!a.workspace.empty()) {
    std::string box;
    for (double v : a.workspace) box += (box.empty() ? "" : ",") + fmt::format("{}", v);
    w.insert(w.end(), {"--workspace", box});
  }
  // Not journaled (a property of the bench's AE board, measured or not): given again.
  if (a.ae_latency_s) w.insert(w.end(), {"--ae-latency", fmt::format("{}", *a.ae_latency_s)});
  if (a.sweep_sd_mm) w.insert(w.end(), {"--sweep-sd-mm", fmt::format("{}", *a.sweep_sd_mm)});
  if (!a.resume.empty()) {  // options that override the journal's devices must be given again
    const auto& h = a.hardware;
    if (!h.robot_host.empty()) w.insert(w.end(), {"--robot", h.robot_host});
    if (!h.ae_device.empty()) w.insert(w.end(), {"--ae", h.ae_device});
    if (h.rtde_port) w.insert(w.end(), {"--rtde-port", std::to_string(*h.rtde_port)});
    if (h.secondary_port)
      w.insert(w.end(), {"--secondary-port", std::to_string(*h.secondary_port)});
    if (h.dashboard_port)
      w.insert(w.end(), {"--dashboard-port", std::to_string(*h.dashboard_port)});
    if (a.baud_given) w.insert(w.end(), {"--baud", std::to_string(h.baud)});
    if (!h.tracker.empty())
      w.insert(w.end(), {"--tracker", h.tracker, "--tracker-tool", h.tracker_tool});
  }
  return w;
}

/// The files of this run (checkCollectFiles): what it reads and writes.
template <class CollectArgs>
CollectFiles collectFiles(const CollectArgs& a) {
  CollectFiles f;
  f.resuming = !a.resume.empty();
  f.result = a.output;
  f.dataset =
      a.dataset.empty() ? withSuffix(a.output, ".data.csv") : std::filesystem::path(a.dataset);
  f.journal = f.resuming ? std::filesystem::path(a.resume)
                         : (a.journal.empty() ? withSuffix(a.output, ".journal.jsonl")
                                              : std::filesystem::path(a.journal));
  // A resumed run may have its tracker from the journal: its marker result is checked too.
  if (!a.hardware.tracker.empty() || f.resuming) f.marker_result = markerResultPath(a.output);
  if (!a.sim_config.empty()) f.inputs.emplace_back(a.sim_config, "the simulator config (--sim)");
  if (!a.teach.empty()) f.inputs.emplace_back(a.teach, "the teach file (--teach)");
  if (!a.protocol.empty() && !namedProtocol(a.protocol) && a.protocol != "adaptive")
    f.inputs.emplace_back(a.protocol, "the protocol (--protocol)");
  return f;
}

/// --skip-target checked and noted; then every target the run would collect checked against
/// the largest single rotation (a target no move may reach is refused now, not at every try).
template <class CollectArgs, class PreparedRun>
void checkTargets(const CollectArgs& a, PreparedRun& r) {
  for (const int n : a.skip_targets) {
    const int k = n - 1;
    if (k < 0 || k >= static_cast<int>(r.protocol.targets.size()))
      throw InvalidArgument(fmt::format(
          "--skip-target {}: the journal's protocol has targets 1..{} (the number a pause "
          "prints as 'target N of M')",
          n, r.protocol.targets.size()));
    if (r.contents->hasTarget(k))
      throw InvalidArgument(fmt::format("--skip-target {}: that target is already recorded", n));
    if (!r.contents->isSkipped(k) &&
        std::find(r.new_skips.begin(), r.new_skips.end(), k) == r.new_skips.end())
      r.new_skips.push_back(k);
  }
  std::vector<int> skipped = r.contents ? r.contents->skipped : std::vector<int>{};
  skipped.insert(skipped.end(), r.new_skips.begin(), r.new_skips.end());
  const std::string source =
      r.contents ? fmt::format("the protocol in journal {}", r.journal_path.string())
                 : fmt::format("--protocol {}", a.protocol);
  checkReachable(
      r.protocol, r.opt.safety.max_move_rad, r.opt.reorder_targets, skipped, source,
      r.contents ? resumeCommand(r.journal_path, a.output, resumeExtra(a)) : std::string());
}

}  // namespace aecal::cli
