#pragma once
/// \file
/// The collection journal: JSON lines, one record per line, each line written with a single
/// write(2), then fsync(2)ed, before the engine goes on. An observation exists when, and only
/// when, its line is complete in the journal: a run killed at any instant resumes
/// (`aecal collect --resume JOURNAL`) without repeating or losing one. The data set is derived
/// from the journal (datasetFromJournal). Format: docs/collect.md.
///
/// Line types ("type" key):
///   header       first line: format, version, protocol, taught poses, probe, strategy, context
///   origin       the first mid-plane alignment at the taught origin O (the protocol's reference)
///   observation  one recorded target: target index, label, pose, reading, p, TC profile, costs,
///                and the tracked marker's pose when a tracker was recorded
///   estimate     an online estimate (informational; recomputed on resume)
///   pause        why the run stopped and what to do (informational)
///   target       a target chosen during the run, appended to the protocol
///   undo         an observation withdrawn (its target may be recorded again)
///   skip         a target the run gives up on (`aecal collect --resume J --skip-target N`)
///   end          the protocol is complete
/// Poses are 16 numbers, row-major 4x4, mm. Rotations in the protocol are radians.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "aecal/core/dataset.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/core/teach.hpp"

namespace aecal::collect {

inline constexpr int kJournalVersion = 1;

/// What the user taught (core/teach.hpp); the journal header keeps it so a resumed run plans
/// from the same poses.
using Teach = aecal::Teach;

/// What a mid-plane search cost (also kept per observation in the journal).
struct SearchCost {
  std::string strategy;
  int moves = 0;          ///< moves along the search axis
  int reads = 0;          ///< AE frames read during the search
  double duration_s = 0;  ///< Clock time of the search [s]
  double approach_s = 0;  ///< Clock time of the moves to the search start [s]
  double fitted_sigma_mm = 0;
  double gap_mm = 0;           ///< adjust gap the search started from [mm]
  bool estimate_used = false;  ///< planned with an online estimate (not the taught X)
};

/// One recorded target.
struct JournalObservation {
  int target = -1;  ///< index in the protocol (-1: the origin alignment)
  Observation observation;
  SearchCost cost;
};

/// Everything read back from a journal.
struct JournalContents {
  nlohmann::json header;  ///< the header line as written
  Protocol protocol;
  Teach teach;
  ProbeGeometry probe;
  std::string strategy;
  nlohmann::json context;  ///< caller's opaque data (e.g. the simulator config and seed)
  std::optional<JournalObservation> origin;
  std::vector<JournalObservation> observations;  ///< in journal order
  std::vector<int> skipped;                      ///< targets given up on ("skip" lines)
  bool ended = false;
  /// Byte length of the complete lines; a torn last line (a crash mid-write) lies beyond it
  /// and is dropped, with `warning` saying so.
  std::uintmax_t valid_bytes = 0;
  std::string warning;

  /// True if target `k` already has an observation.
  bool hasTarget(int k) const;
  /// True if target `k` was given up on (a "skip" line).
  bool isSkipped(int k) const;
};

/// Appends lines, each made durable (write + fsync) before the call returns.
class JournalWriter {
 public:
  /// Create a new journal at `path` with its header, atomically: the path holds the complete
  /// header or does not exist, whenever the process dies (temporary file, fsync, rename
  /// without replacing). Fails with IoError naming the path if it exists, so a previous run
  /// is never overwritten; InvalidArgument for a protocol label that cannot be a tag.
  static JournalWriter create(const std::filesystem::path& path, const Protocol& protocol,
                              const Teach& teach, const ProbeGeometry& probe,
                              const std::string& strategy, const nlohmann::json& context);
  /// Reopen an existing journal for appending after `contents` were read from it; a torn last
  /// line is cut off first.
  static JournalWriter resume(const std::filesystem::path& path, const JournalContents& contents);

  JournalWriter(JournalWriter&& other) noexcept;
  JournalWriter& operator=(JournalWriter&& other) noexcept;
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;
  ~JournalWriter();

  void writeOrigin(const JournalObservation& origin);
  void writeObservation(const JournalObservation& observation);
  void writeEstimate(std::size_t n, const Eigen::Isometry3d& tool_T_image,
                     const std::optional<Eigen::Vector4d>& corner_sigma_mm, double time_s);
  void writePause(const std::string& status, const std::string& message, double time_s);
  /// A target chosen during the run (a TargetSource, e.g. the adaptive protocol): appended to
  /// the protocol as index `index`, which must equal the number of targets so far. Written
  /// before the target is collected, so a resumed run collects it instead of choosing anew.
  void writeTarget(std::size_t index, const ProtocolTarget& target, double time_s);
  /// The observation of `target` is withdrawn (manual mode's undo); reading drops it, and the
  /// target may be recorded again.
  void writeUndo(int target, double time_s);
  /// Target `target` (a protocol index) is given up on: a resumed run does not collect it.
  void writeSkip(int target, const std::string& reason, double time_s);
  void writeEnd(double time_s);
  /// Write any JSON object as one line (must have a "type").
  void writeLine(const nlohmann::json& line);
  /// Close the file (idempotent; the destructor closes too).
  void close() noexcept;
  const std::filesystem::path& path() const { return path_; }

 private:
  JournalWriter(std::filesystem::path path, int fd) : path_(std::move(path)), fd_(fd) {}
  std::filesystem::path path_;
  int fd_ = -1;
};

/// Reads a journal by the input policy (aecal/core/input_file.hpp). Throws IoError if it
/// cannot be read (naming what the path really is), ParseError (file:line) for a bad line other
/// than a torn last one.
JournalContents readJournal(const std::filesystem::path& path);
/// The same on a journal's text in memory; `name` is the file name in messages.
JournalContents parseJournal(std::string_view text, const std::string& name);

/// The data set of a journal: its observations in journal order, its probe, provenance
/// "aecal collect journal <file>". The origin alignment is not part of it. The robot's reported
/// poses as keepReportedPosesIfAll() leaves them.
Dataset datasetFromJournal(const JournalContents& contents, const std::string& journal_name);

/// Clears Observation::reported_base_T_tool on every observation unless all have it: a data set
/// has it on all observations or none (docs/formats.md "Reported poses"), and a journal begun by
/// aecal 0.1 (which did not keep the robot's report) and resumed by a later aecal has it on the
/// later observations only. The journal itself keeps every report it holds.
void keepReportedPosesIfAll(std::vector<Observation>& observations);

/// JSON of a pose: 16 numbers, row-major [mm].
nlohmann::json poseToJson(const Eigen::Isometry3d& T);
/// Inverse of poseToJson; throws InvalidArgument naming `what` if not 16 numbers or the
/// rotation is not orthonormal (to 1e-6).
Eigen::Isometry3d poseFromJson(const nlohmann::json& j, const std::string& what);

}  // namespace aecal::collect
