// The output policy through the real binary (docs/cli.md "Output files"): `-o -`, `--json`,
// symbolic links, devices and FIFOs, planted temporary names, and no output onto an input, the
// journal or another output of the same command; the checks a collection makes before anything
// moves. The simulator runs in process (aecal collect --sim), so each run takes well under 1 s.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using namespace aecal_cli_test;

namespace {

/// A small simulated data set (CSV + sidecar) at `csv`.
void simulate(const fs::path& csv) {
  const Run r = aecal({"simulate", "--protocol", "quick", "--seed", "3", "-o", csv.string()});
  INFO(r.out << r.err);
  REQUIRE(r.status == 0);
}

/// A collection on the simulator; its result at dir/result.json.
void collect(const fs::path& dir) {
  const Run r = aecal(
      {"collect", "--sim", "-q", "--protocol", "quick", "-o", (dir / "result.json").string()});
  INFO(r.out << r.err);
  REQUIRE(r.status == 0);
}

}  // namespace

TEST_CASE("aecal solve -o - and --json print the result JSON on stdout, the summary on stderr",
          "[cli][outputs]") {
  Scratch dir;
  const fs::path csv = dir.path / "d.csv";
  simulate(csv);
  for (const std::vector<std::string>& how :
       {std::vector<std::string>{"-o", "-"}, std::vector<std::string>{"--json"}}) {
    std::vector<std::string> args{"solve", csv.string()};
    args.insert(args.end(), how.begin(), how.end());
    const Run r = aecal(args);
    INFO(how[0] << "\n" << r.err);
    REQUIRE(r.status == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);  // nothing but JSON on stdout
    CHECK(j.at("format") == "aecal-result");
    CHECK(contains(r.err, "X = tool_T_image"));
    // docs/formats.md: "name:hex" for each file of the data set.
    const std::string sha = j.at("input_sha256").get<std::string>();
    CHECK(sha.rfind("d.csv:", 0) == 0);
    CHECK(contains(sha, ", d.meta.json:"));
  }
  CHECK_FALSE(fs::exists("-"));
  CHECK_FALSE(fs::exists(dir.path / "-"));
}

TEST_CASE("aecal export and report write to stdout with -o -", "[cli][outputs]") {
  Scratch dir;
  collect(dir.path);
  const fs::path result = dir.path / "result.json";
  const Run e = aecal({"export", result.string(), "--format", "tfm", "-o", "-"});
  INFO(e.err);
  REQUIRE(e.status == 0);
  CHECK(e.out.rfind("#Insight Transform File", 0) == 0);
  const Run h = aecal({"report", result.string(), "--no-timestamp", "-o", "-"});
  INFO(h.err);
  REQUIRE(h.status == 0);
  CHECK(h.out.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(contains(h.err, "report written to standard output"));
  CHECK_FALSE(fs::exists(dir.path / "-"));
}

TEST_CASE(
    "an output that is a symbolic link, a device, a FIFO or an open descriptor is never "
    "replaced",
    "[cli][outputs]") {
  Scratch dir;
  const fs::path csv = dir.path / "d.csv";
  simulate(csv);
  SECTION("a link to a regular file: the target gets the result, the link stays") {
    std::ofstream(dir.path / "real.json") << "old";
    fs::create_symlink(dir.path / "real.json", dir.path / "link.json");
    const Run r = aecal({"solve", csv.string(), "-o", (dir.path / "link.json").string()});
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(fs::is_symlink(dir.path / "link.json"));
    CHECK(nlohmann::json::parse(slurp(dir.path / "real.json")).at("format") == "aecal-result");
  }
  SECTION("a link to a device (like /dev/stdout): written through, the link stays") {
    fs::create_symlink("/dev/null", dir.path / "null.json");
    const Run r = aecal({"solve", csv.string(), "-o", (dir.path / "null.json").string()});
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(fs::is_symlink(dir.path / "null.json"));
    CHECK(fs::is_character_file("/dev/null"));
  }
  SECTION("/dev/fd/1 is this process's stdout") {
    const Run r = aecal({"solve", csv.string(), "-o", "/dev/fd/1"});
    INFO(r.err);
    REQUIRE(r.status == 0);
    // The summary, the JSON, then "result written to /dev/fd/1", in the order written.
    const auto brace = r.out.find("\n{");
    const auto end = r.out.rfind("\n}\n");
    REQUIRE(brace != std::string::npos);
    REQUIRE(end != std::string::npos);
    CHECK(nlohmann::json::parse(r.out.substr(brace, end + 3 - brace)).at("format") ==
          "aecal-result");
    CHECK(contains(r.out.substr(end), "result written to /dev/fd/1"));
    CHECK(contains(r.out.substr(0, brace), "X = tool_T_image"));
  }
  SECTION("a FIFO: written directly, still a FIFO") {
    const fs::path fifo = dir.path / "pipe.json";
    REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
    std::string received;
    std::thread reader([&] { received = slurp(fifo); });
    const Run r = aecal({"solve", csv.string(), "-o", fifo.string()});
    // Should aecal not have opened the FIFO, release the reader (it then reads nothing).
    if (const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK); fd >= 0) ::close(fd);
    reader.join();
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(fs::is_fifo(fifo));
    CHECK(nlohmann::json::parse(received).at("format") == "aecal-result");
  }
  SECTION("a planted link at the temporary name is not followed") {
    // The old writer wrote OUTPUT.tmp (following a link planted there) and renamed it.
    std::ofstream(dir.path / "victim") << "keep me";
    fs::create_symlink(dir.path / "victim", dir.path / "out.json.tmp");
    const Run r = aecal({"solve", csv.string(), "-o", (dir.path / "out.json").string()});
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(slurp(dir.path / "victim") == "keep me");
    CHECK(nlohmann::json::parse(slurp(dir.path / "out.json")).at("format") == "aecal-result");
    for (const auto& e : fs::directory_iterator(dir.path))  // no temporary left behind
      CHECK(e.path().filename().string().find(".tmp-") == std::string::npos);
  }
  SECTION("a link to nothing is refused, and made nothing") {
    fs::create_symlink(dir.path / "nowhere" / "x.json", dir.path / "dangling.json");
    const Run r = aecal({"solve", csv.string(), "-o", (dir.path / "dangling.json").string()});
    CHECK(r.status == 1);
    CHECK(contains(r.err, "symbolic link to"));
    CHECK_FALSE(fs::exists(dir.path / "nowhere"));
  }
}

TEST_CASE("no output of a command lands on its input, its journal or another of its outputs",
          "[cli][outputs]") {
  Scratch dir;
  const fs::path csv = dir.path / "d.csv";
  simulate(csv);
  const std::string csv_bytes = slurp(csv), side_bytes = slurp(dir.path / "d.meta.json");
  SECTION("solve -o onto its own CSV, its sidecar, or a link or hard link to them") {
    fs::create_symlink(csv, dir.path / "alias.json");
    fs::create_hard_link(dir.path / "d.meta.json", dir.path / "hard.json");
    for (const fs::path& o : {csv, dir.path / "d.meta.json", dir.path / "alias.json",
                              dir.path / "hard.json", dir.path / "." / "d.csv"}) {
      const Run r = aecal({"solve", csv.string(), "-o", o.string()});
      INFO(o << "\n" << r.err);
      CHECK(r.status == 1);
      CHECK(contains(r.err, "are the same file"));
      CHECK(contains(r.err, "which this command reads"));
    }
    CHECK(slurp(csv) == csv_bytes);
    CHECK(slurp(dir.path / "d.meta.json") == side_bytes);
  }
  SECTION("report -o and export -o onto the result, or onto the data set it names") {
    collect(dir.path);
    const fs::path result = dir.path / "result.json";
    const std::string before = slurp(result);
    const Run rep = aecal({"report", result.string(), "-o", result.string()});
    CHECK(rep.status == 1);
    CHECK(contains(rep.err, "the report (-o) and the result (RESULT)"));
    const Run named =
        aecal({"report", result.string(), "-o", (dir.path / "result.data.csv").string()});
    CHECK(named.status == 1);
    CHECK(contains(named.err, "the data set the result names"));
    const Run ex = aecal({"export", result.string(), "--format", "ros", "-o", result.string()});
    CHECK(ex.status == 1);
    CHECK(contains(ex.err, "the export (-o) and the result (RESULT)"));
    CHECK(slurp(result) == before);
  }
  SECTION("collect: result, data set and journal are three files, none of them an input") {
    const std::string p = (dir.path / "p.json").string();
    std::ofstream(p)
        << R"({"name": "p", "targets": [{"rotation_deg": [0, 20, 0], "ae_xz_mm": [0, 20]}]})";
    const std::string j = (dir.path / "j.jsonl").string(), jc = (dir.path / "j.csv").string(),
                      x = (dir.path / "x.json").string(), r = (dir.path / "r.json").string();
    const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
        {{"--journal", j, "-o", j}, "the result (-o) and the journal (--journal)"},
        {{"--journal", jc, "--dataset", jc, "-o", r},
         "the data set (--dataset) and the journal (--journal)"},
        {{"--dataset", x, "-o", x}, "the result (-o) and the data set (--dataset)"},
        {{"--dataset", (dir.path / "y.csv").string(), "-o", (dir.path / "y.meta.json").string()},
         "the data set (--dataset)'s sidecar"},
        {{"-o", p}, "the result (-o) and the protocol (--protocol)"}};
    for (const auto& [args, message] : cases) {
      std::vector<std::string> argv{"collect", "--sim", "-q", "--protocol", p};
      argv.insert(argv.end(), args.begin(), args.end());
      const Run run = aecal(argv);
      INFO(run.err);
      CHECK(run.status == 1);
      CHECK(contains(run.err, message));
      CHECK(contains(run.err, "Nothing was written"));
    }
    for (const auto& e : fs::directory_iterator(dir.path)) {  // nothing started
      INFO(e.path());
      CHECK(e.path().extension() != ".jsonl");
    }
    CHECK_FALSE(fs::exists(x));
  }
}

TEST_CASE("aecal collect finds output problems before the robot moves", "[cli][outputs]") {
  Scratch dir;
  const std::string journal = (dir.path / "j.jsonl").string();
  SECTION("a data set name that is neither .csv nor .json") {
    const Run r =
        aecal({"collect", "--sim", "-q", "--protocol", "quick", "--journal", journal, "--dataset",
               (dir.path / "x.txt").string(), "-o", (dir.path / "r.json").string()});
    CHECK(r.status == 1);
    CHECK(contains(r.err, "unknown extension '.txt'"));
  }
  SECTION("a folder no file can be created in") {
    // /proc takes no new files, even for root (a chmod 0555 folder would not stop root).
    const Run r = aecal({"collect", "--sim", "-q", "--protocol", "quick", "--journal", journal,
                         "-o", "/proc/aecal-result.json"});
    CHECK(r.status == 1);
    CHECK(contains(r.err, "the result (-o) cannot write '/proc/aecal-result.json'"));
  }
  CHECK_FALSE(fs::exists(journal));  // refused before the journal (or anything) was made
}

TEST_CASE("a collection killed while creating its journal leaves none, or one with its header",
          "[cli][journal]") {
  // A file-size limit of 512 bytes kills the process (SIGXFSZ) in the first write larger than
  // that: the journal header (several kB with the simulator config). That is kill -9 at the
  // worst instant for a journal made by open(O_CREAT) and then written: a 0-byte journal that
  // no --resume and no new run could get past.
  Scratch dir;
  const fs::path out = dir.path / "result.json";
  const Run killed =
      aecal({"collect", "--sim", "-q", "--protocol", "quick", "-o", out.string()}, "ulimit -f 1;");
  INFO(killed.err);
  CHECK(killed.status != 0);
  const fs::path journal = dir.path / "result.journal.jsonl";
  CHECK_FALSE(fs::exists(journal));
  // The same command again (no limit) just works.
  const Run again = aecal({"collect", "--sim", "-q", "--protocol", "quick", "-o", out.string()});
  INFO(again.err);
  CHECK(again.status == 0);
}

TEST_CASE("aecal collect --resume of a complete journal says so and changes nothing in it", "[cli][journal]") {
  Scratch dir;
  collect(dir.path);
  const fs::path journal = dir.path / "result.journal.jsonl";
  const std::string before = slurp(journal);
  const Run r = aecal(
      {"collect", "-q", "--resume", journal.string(), "-o", (dir.path / "again.json").string()});
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(contains(r.err, "is complete"));
  CHECK(slurp(journal) == before);
  // The result is solved again from the same observations: the same X.
  const auto X = [](const fs::path& p) {
    return nlohmann::json::parse(slurp(p)).at("tool_T_image");
  };
  CHECK(X(dir.path / "again.json") == X(dir.path / "result.json"));
  // collect records the checksums of the data set the result was solved from.
  const std::string sha =
      nlohmann::json::parse(slurp(dir.path / "again.json")).at("input_sha256").get<std::string>();
  CHECK(sha.rfind("again.data.csv:", 0) == 0);
  CHECK(contains(sha, ", again.data.meta.json:"));
}

namespace {
/// The journal's lines, with line `n` (0-based) replaced by `edit`(its JSON).
void editLine(const fs::path& journal, std::size_t n,
              const std::function<void(nlohmann::json&)>& edit) {
  std::ifstream in(journal);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  nlohmann::json j = nlohmann::json::parse(lines.at(n));
  edit(j);
  lines[n] = j.dump();
  std::ofstream o(journal, std::ios::trunc);
  for (const auto& l : lines) o << l << "\n";
}
}  // namespace

TEST_CASE("journal errors name the file, the line and what to do", "[cli][journal]") {
  Scratch dir;
  collect(dir.path);
  const fs::path journal = dir.path / "result.journal.jsonl";
  SECTION("a label that cannot be a tag") {
    editLine(journal, 0, [](nlohmann::json& h) { h["protocol"]["targets"][0]["label"] = "a;b"; });
  }
  SECTION("a context that is not an object") {
    editLine(journal, 0, [](nlohmann::json& h) { h["context"] = 5; });
  }
  const Run r =
      aecal({"collect", "-q", "--resume", journal.string(), "-o", (dir.path / "r2.json").string()});
  INFO(r.err);
  CHECK(r.status == 1);
  CHECK(contains(r.err, journal.string() + ":1:"));
  CHECK_FALSE(contains(r.err, "internal error"));
  CHECK(contains(r.err, "start a new collection"));
  CHECK_FALSE(fs::exists(dir.path / "r2.json"));
}

TEST_CASE(
    "a target no move can reach is refused when the protocol is read, and resume can skip "
    "it",
    "[cli][journal]") {
  Scratch dir;
  // 150 deg about z: more than one move may rotate (100.3 deg).
  const std::string far = (dir.path / "far.json").string();
  std::ofstream(far) << R"({"name": "far", "targets": [
    {"rotation_deg": [20, 0, 0], "ae_xz_mm": [-8, 20], "label": "a"},
    {"rotation_deg": [0, 0, 150], "ae_xz_mm": [0, 20], "label": "far"}]})";
  const Run refused =
      aecal({"collect", "--sim", "-q", "--protocol", far, "-o", (dir.path / "f.json").string()});
  INFO(refused.err);
  CHECK(refused.status == 1);
  CHECK(contains(refused.err, "target 2 (far) needs a rotation of"));
  CHECK(contains(refused.err, "at most 100.3 deg"));
  CHECK_FALSE(fs::exists(dir.path / "f.journal.jsonl"));

  // A journal holding such a target (written by an aecal that did not check): resume names
  // the way on, and that command, run as printed, finishes without it.
  collect(dir.path);
  const fs::path journal = dir.path / "result.journal.jsonl";
  std::vector<std::string> kept;
  {
    std::ifstream in(journal);
    for (std::string l; std::getline(in, l);) {
      const nlohmann::json j = nlohmann::json::parse(l);
      const std::string type = j.at("type");
      if (type == "end" || (type == "observation" && j.at("target") == 3)) continue;
      kept.push_back(l);
    }
  }
  {
    std::ofstream o(journal, std::ios::trunc);
    for (const auto& l : kept) o << l << "\n";
  }
  editLine(journal, 0, [](nlohmann::json& h) {
    h["protocol"]["targets"][3]["rotation_rad"] = {0.0, 0.0, 150.0 * M_PI / 180.0};
  });
  const std::string before = slurp(journal);
  const Run paused =
      aecal({"collect", "-q", "--resume", journal.string(), "-o", (dir.path / "r.json").string()});
  INFO(paused.err);
  CHECK(paused.status == 1);
  CHECK(slurp(journal) == before);
  const auto at = paused.err.find(" collect --resume ");
  REQUIRE(at != std::string::npos);
  const auto line_start = paused.err.rfind('\n', at) + 1;
  std::string command = paused.err.substr(line_start, paused.err.find('\n', at) - line_start);
  CHECK(contains(command, "--skip-target 4"));
  const Run skipped = shell(command + " -q");  // the printed command, pasted into a shell
  INFO(skipped.err);
  CHECK(skipped.status == 0);
  std::ifstream in(journal);
  int skips = 0;
  for (std::string l; std::getline(in, l);)
    if (nlohmann::json::parse(l).at("type") == "skip") ++skips;
  CHECK(skips == 1);
}

TEST_CASE("default aecal simulate + aecal solve land within 0.2 mm of the truth, and a wrong SOS is caught",
          "[cli][verdict]") {
  // Issue 13's judged case: `aecal simulate` localises with the water's SOS unless told
  // otherwise, and the default solve is within 0.2 mm of the truth at the corners (seed 1:
  // 0.08 mm, predicted sigma 0.09 mm). With --assumed-sos 1540 (3.9 % too fast for 20 C water)
  // the solve's scale test says so, names the SOS and estimates the scale; the corners are
  // then within 3 predicted sigmas (the corner sigma predicts the RMS of the error's norm).
  Scratch dir;
  const fs::path csv = dir.path / "d.csv", sos = dir.path / "sos.csv";
  const Run sim = aecal({"simulate", "--protocol", "full", "--seed", "1", "-o", csv.string()});
  INFO(sim.out << sim.err);
  REQUIRE(sim.status == 0);
  CHECK(contains(sim.out, "true 1482.38 m/s (water 20.0 C), assumed 1482.38 m/s"));
  const Run r = aecal({"solve", csv.string(), "--json"});
  INFO(r.err);
  REQUIRE(r.status == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (double e : j.at("truth_errors").at("corner_mm")) CHECK(e < 0.2);
  CHECK(j.at("noise_model").at("model") == "estimated");
  CHECK(j.at("scale_test").at("significant") == false);
  CHECK(contains(r.err, "noise model: estimated from the residuals"));

  const Run sim2 = aecal({"simulate", "--protocol", "full", "--seed", "1", "--assumed-sos", "1540",
                          "-o", sos.string()});
  REQUIRE(sim2.status == 0);
  CHECK(contains(sim2.out, "assumed 1540.00 m/s"));
  const Run s = aecal({"solve", sos.string(), "--json"});
  INFO(s.err);
  REQUIRE(s.status == 0);
  const nlohmann::json k = nlohmann::json::parse(s.out);
  CHECK(k.at("scale_test").at("significant") == true);
  CHECK(k.at("scale_estimated") == true);
  CHECK(contains(s.err, "the speed of sound used, 1540 m/s, looks wrong"));
  const std::vector<double> sigma = k.at("corner_sigma_mm");
  const std::vector<double> err = k.at("truth_errors").at("corner_mm");
  for (std::size_t c = 0; c < 4; ++c) CHECK(err[c] < 3.0 * sigma[c]);
}
