// The simulated controller's dashboard server commands: the replies of a real e-Series (CB3
// with SimControllerOptions::e_series false) and the state changes they make, as
// Universal_Robots_Client_Library's DashboardClient (G5 policy) expects them: it sends a
// command, matches the reply against a pattern, then polls `robotmode` or `programState` until
// the state it expects shows (docs/hardware.md lists the commands and what was checked).

#include <filesystem>
#include <fstream>
#include <sstream>

#include "aecal/core/error.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/ur/dashboard.hpp"

namespace aecal::sim_servers {
namespace {

namespace rtde = ur::rtde;

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return std::string(s.substr(b, e - b));
}

/// "load <arg>" -> "<arg>" when `cmd` is `word` followed by a space; std::nullopt otherwise.
std::optional<std::string> argumentOf(const std::string& cmd, std::string_view word) {
  if (!cmd.starts_with(word)) return std::nullopt;
  if (cmd.size() == word.size()) return std::string();
  if (cmd[word.size()] != ' ') return std::nullopt;
  return trim(std::string_view(cmd).substr(word.size() + 1));
}

std::string fileName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

/// A loaded program without a script behind it: it runs, and can be paused and stopped,
/// until stopped (as the empty programs URCL's examples load do).
std::string waitingProgram() { return "def waiting():\n  while True:\n    sync()\n  end\nend\n"; }

}  // namespace

std::string SimController::dashboardCommand(const std::string& command) {
  const std::string cmd = trim(command);
  if (cmd == "unlock protective stop") return unlockProtectiveStop();
  std::lock_guard lk(m_);
  const ControllerSnapshot s = snapshot();
  if (cmd == "robotmode")
    return std::string("Robotmode: ") + ur::dashboard::robotModeName(s.robot_mode);
  if (cmd == "safetystatus" && options_.e_series) {
    return std::string("Safetystatus: ") + ur::dashboard::safetyModeName(s.safety_mode);
  }
  if (cmd == "safetymode") {
    return std::string("Safetymode: ") + ur::dashboard::safetyModeName(s.safety_mode);
  }
  if (cmd == "is in remote control" && options_.e_series) {
    return options_.remote_control ? "true" : "false";
  }
  if (cmd == "get operational mode" && options_.e_series) {
    return "NONE";  // no operational-mode password set, as on a fresh controller
  }
  if (cmd == "get serial number") return kSerialNumber;
  if (cmd == "get robot model") return kRobotModel;
  if (cmd == "close safety popup") return "closing safety popup";
  if (cmd == "close popup") return "closing popup";
  if (argumentOf(cmd, "popup")) return "showing popup";
  if (const auto text = argumentOf(cmd, "addToLog")) {
    if (text->empty()) return "No log message to add";
    program_messages_.push_back("log: " + *text);
    return "Added log message";
  }
  if (cmd == "PolyscopeVersion") {
    const auto v = controllerVersion();
    return "URSoftware " + std::to_string(v.major) + "." + std::to_string(v.minor) + "." +
           std::to_string(v.bugfix) + "." + std::to_string(v.build) + " (aecal simulator)";
  }
  if (cmd == "power on" || cmd == "power off" || cmd == "brake release" || cmd == "shutdown") {
    return powerCommandLocked(cmd);
  }
  if (cmd == "saveLog") return "Log saved to disk";
  if (const auto file = argumentOf(cmd, "load installation")) {
    return "Loading installation: " + *file;
  }
  if (cmd == "restart safety") {
    // Clears a protective stop and leaves the arm powered off, as the controller does.
    world_->robot().unlockProtectiveStop();
    protective_stop_since_s_.reset();
    powerCommandLocked("power off");
    return "Restarting safety";
  }
  if (cmd == "quit") return "Disconnected";
  return programCommandLocked(cmd);
}

std::string SimController::powerCommandLocked(const std::string& cmd) {
  namespace mode = rtde::robot_mode;
  if (cmd == "power off" || cmd == "shutdown") {
    runner_.stop();
    watchdog_.reset();
    world_->robot().stop();
    robot_mode_ = mode::kPowerOff;
    return cmd == "shutdown" ? "Shutting down" : "Powering off";
  }
  if (cmd == "power on") {
    if (robot_mode_ == mode::kPowerOff) robot_mode_ = mode::kIdle;  // brakes still on
    return "Powering on";
  }
  // brake release: from power off the controller powers on first.
  robot_mode_ = mode::kRunning;
  return "Brake releasing";
}

std::string SimController::programCommandLocked(const std::string& cmd) {
  const std::string loaded_name = loaded_program_.empty() ? "<unnamed>" : fileName(loaded_program_);
  if (cmd == "programState") {
    const ControllerSnapshot s = snapshotLocked();
    if (runner_.running()) {
      return std::string(runner_.paused() ? "PAUSED " : "PLAYING ") + runner_.name();
    }
    if (s.runtime_state == rtde::runtime_state::kPlaying) return "PLAYING <unnamed>";
    return "STOPPED " + loaded_name;
  }
  if (cmd == "running") {
    return runner_.running() && !runner_.paused() ? "Program running: true"
                                                  : "Program running: false";
  }
  if (cmd == "get loaded program") {
    return loaded_program_.empty() ? "No program loaded" : "Loaded program: " + loaded_program_;
  }
  if (cmd == "isProgramSaved") return loaded_program_.empty() ? "false" : "true " + loaded_name;
  if (const auto path = argumentOf(cmd, "load"); path && !cmd.starts_with("load installation")) {
    if (path->empty() || !path->ends_with(".urp")) return "File not found: " + *path;
    if (!options_.programs_dir.empty()) {
      const auto script = std::filesystem::path(options_.programs_dir) /
                          std::filesystem::path(fileName(*path)).replace_extension(".script");
      if (!std::filesystem::is_regular_file(script)) return "File not found: " + *path;
    }
    runner_.stop();
    loaded_program_ = *path;
    return "Loading program: " + *path;
  }
  if (cmd == "play") {
    const RobotState state = world_->robot().state();
    if (loaded_program_.empty() || robot_mode_ != rtde::robot_mode::kRunning ||
        state == RobotState::ProtectiveStop || state == RobotState::EmergencyStop ||
        state == RobotState::Disconnected) {
      return "Failed to execute: play";
    }
    if (runner_.paused() && runner_.name() == loaded_name) {
      runner_.resume();
      return "Starting program";
    }
    std::string text = waitingProgram();
    if (!options_.programs_dir.empty()) {
      const auto script = std::filesystem::path(options_.programs_dir) /
                          std::filesystem::path(loaded_name).replace_extension(".script");
      std::ifstream in(script);
      std::ostringstream ss;
      ss << in.rdbuf();
      text = ss.str();
    }
    urscript::Program program;
    try {
      program = urscript::parseProgram(text);
    } catch (const ParseError& e) {
      last_script_error_ = e.what();
      program_messages_.push_back(e.what());
      return "Failed to execute: play";
    }
    program.name = loaded_name;  // programState names the loaded file
    watchdog_.reset();
    runner_.start(std::move(program));
    stepProgramLocked();
    return "Starting program";
  }
  if (cmd == "pause") {
    if (!runner_.running() || runner_.paused()) return "Failed to execute: pause";
    runner_.pause();
    return "Pausing program";
  }
  if (cmd == "stop") {
    if (!runner_.running()) return "Failed to execute: stop";
    runner_.stop();
    watchdog_.reset();
    world_->robot().stop();
    return "Stopped";
  }
  return "could not understand: '" + cmd + "'";
}

}  // namespace aecal::sim_servers
