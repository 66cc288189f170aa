#pragma once
// The command line the simulator's collection benchmarks share: `--seeds N` (runs per row) and
// `--journal-dir DIR` (where the runs' journals go; default the temporary folder, and
// TMPDIR=/dev/shm keeps them off the disk: docs/benchmarks.md); and the journal of one run.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

namespace aecal::benchmarks {

struct SeedArgs {
  int seeds = 0;
  std::filesystem::path journal_dir;
};

inline SeedArgs parseSeedArgs(int argc, char** argv, int default_seeds) {
  SeedArgs a{default_seeds, std::filesystem::temp_directory_path()};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string option = argv[i];
    if (option == "--seeds") a.seeds = std::atoi(argv[i + 1]);
    if (option == "--journal-dir") a.journal_dir = argv[i + 1];
  }
  return a;
}

/// The journal file of one benchmark run, a local of the run: removed when made (a crashed
/// run's leftover) and again when the run is done, so a benchmark leaves no journals behind.
class RunJournal {
 public:
  explicit RunJournal(std::filesystem::path p) : path(std::move(p)) {
    std::filesystem::remove(path);
  }
  ~RunJournal() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  const std::filesystem::path path;
};

}  // namespace aecal::benchmarks
