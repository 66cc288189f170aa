#pragma once
// The real `aecal` binary run from a test as a user would run it: a scratch folder, the command
// with stdout and stderr kept apart, its exit status. Shared by the CLI tests (bench_cli_*.cpp);
// AECAL_EXE is the binary under test (tests/integration/CMakeLists.txt). The namespace is not
// under aecal:: so that the function aecal() does not clash with the namespace.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

extern char** environ;

namespace aecal_cli_test {

struct Scratch {
  Scratch() {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() / ("aecal_cli_" + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path path;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Run {
  int status = -1;
  std::string out, err;
};

/// Runs `argv` with stdout and stderr kept apart (through files); stdin /dev/null.
inline Run spawn(std::vector<std::string> argv) {
  static int counter = 0;
  const std::filesystem::path base =
      std::filesystem::temp_directory_path() /
      ("aecal_cli_run_" + std::to_string(::getpid()) + "_" + std::to_string(++counter));
  const std::string out = base.string() + ".out", err = base.string() + ".err";
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, cargv[0], &fa, nullptr, cargv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  REQUIRE(spawned == 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int st = 0;
  while (waitpid(pid, &st, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      FAIL("did not finish within 120 s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  Run r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

/// `aecal ARGS...`, optionally after shell commands (e.g. "ulimit -f 1;").
inline Run aecal(const std::vector<std::string>& args, const std::string& shell_prefix = "") {
  if (shell_prefix.empty()) {
    std::vector<std::string> argv{AECAL_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    return spawn(argv);
  }
  std::string cmd = shell_prefix + " exec '" + std::string(AECAL_EXE) + "'";
  for (const auto& a : args) cmd += " '" + a + "'";
  return spawn({"/bin/sh", "-c", cmd});
}

/// A command line as a user would paste it into a POSIX shell.
inline Run shell(const std::string& command) { return spawn({"/bin/sh", "-c", command}); }

inline bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

}  // namespace aecal_cli_test
