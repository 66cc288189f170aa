#pragma once
/// \file
/// How every aecal writer puts a file on disk, and the check that no output of a command lands
/// on one of its inputs, its journal or another of its outputs. The policy, for users, is in
/// docs/cli.md "Output files":
///
/// - `-` is standard output.
/// - A regular file, or a name that does not exist yet: written to a new temporary file in the
///   same directory (mkstemp: created with O_EXCL, so a link planted under its name is never
///   followed), flushed to disk, then renamed over the name. A reader never sees half a file;
///   a crash leaves the previous file whole. An existing output is replaced (outputs are
///   derived files; inputs and journals are protected by CommandFiles, not by this rule).
/// - A symbolic link is followed: its target is written by the rule above and the link stays.
///   A link to nothing is refused.
/// - /dev/stdout, /dev/stderr, /dev/fd/N: written to that open descriptor.
/// - A character or block device or a FIFO (/dev/null, a named pipe): opened and written
///   directly, never replaced.
/// - A directory or a socket: refused.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace aecal::io {

/// The name that means standard output on the command line (`-o -`).
inline constexpr std::string_view kStandardOutput = "-";

/// True for `-`.
inline bool isStandardOutput(const std::filesystem::path& path) {
  return path.native() == kStandardOutput;
}

/// Writes `text` to `path` by the policy above. IoError naming the path and what to do.
void writeOutputFile(const std::filesystem::path& path, std::string_view text);

/// Checks, before any work is done, that writeOutputFile(`path`) can succeed now: the name is
/// not a directory, a socket or a dangling link, and its directory exists and takes a new
/// file (one is created there and removed). `what` names the output in the message ("the
/// result (-o)"). IoError naming the path and what to do.
void checkOutputWritable(const std::filesystem::path& path, std::string_view what);

/// The files a data set is stored in: `x.csv` and its sidecar `x.meta.json`, or `x.json`.
/// InvalidArgument for another extension.
std::vector<std::filesystem::path> datasetFiles(const std::filesystem::path& path);

/// The files one command reads and writes. check() refuses, before anything is written, an
/// output that is one of the inputs, the journal or another output. Two names are the same
/// file when they resolve to the same absolute path (symbolic links and `..` resolved) or,
/// when both exist, to the same device and inode (hard links). Standard output, devices and
/// FIFOs are not compared (writing them replaces nothing).
class CommandFiles {
 public:
  /// `role` names the file and its option in messages: "the data set (DATA)".
  void input(const std::filesystem::path& path, std::string role);
  void output(const std::filesystem::path& path, std::string role);
  /// A data set's files (datasetFiles), each with `role` ("... sidecar" for the sidecar).
  void datasetInput(const std::filesystem::path& path, const std::string& role);
  void datasetOutput(const std::filesystem::path& path, const std::string& role);
  /// The journal of a collection: never written by another output, whether it is being
  /// created or resumed.
  void journal(const std::filesystem::path& path, std::string role);

  /// InvalidArgument naming both files and roles and what to do, e.g. "the result (-o) would
  /// be written onto 'j.jsonl', the journal (--journal) of this run: that would destroy it.
  /// Nothing was written; give -o another name".
  void check() const;

 private:
  enum class Kind { Input, Output, Journal };
  struct Entry {
    std::filesystem::path path;
    std::string role;
    Kind kind;
  };
  std::vector<Entry> entries_;
};

}  // namespace aecal::io
