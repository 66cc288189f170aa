// aecal-sim: the simulated UR5 and AE board behind the bytes of the real interfaces.
//
// Serves on 127.0.0.1: RTDE (default 30004), the primary and secondary client interfaces
// (30001, 30002: robot state out, URScript in), the dashboard server (29999) and, with
// aecal::serial_ae, the AE board on a pseudo-terminal. Prints one "key=value" line per
// endpoint, then "ready", and runs until SIGINT/SIGTERM or --duration.

#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include <fmt/core.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "aecal/bench/sim_config_file.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/loopback.hpp"
#include "aecal/core/ur_pose.hpp"
#include "aecal/sim/config.hpp"
#include "aecal/sim/faults.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/sim_servers/ur_servers.hpp"
#include "aecal/ur/urscript.hpp"
#include "aecal_cli/number_checks.hpp"
#if AECAL_HAVE_SERIAL_AE
#include "aecal/sim_servers/pty_ae_server.hpp"
#endif
#if AECAL_HAVE_IGTL
#include "aecal/igtl/tracker.hpp"
#endif

namespace {

struct Args {
  /// The controller's and its servers' options that flags set as they are (the defaults are
  /// theirs); run() sets the rest from the fields below (e_series, remote_control, the ports).
  aecal::sim_servers::SimControllerOptions controller;
  aecal::sim_servers::UrServersOptions servers;
  int rtde_port = 30004;
  int primary_port = 30001;
  int secondary_port = 30002;
  int dashboard_port = 29999;
  bool cb3 = false;
  bool local_control = false;
  std::uint64_t seed = 1;
  std::string config_path;
  std::optional<double> protective_stop_at_s;
  std::optional<std::uint64_t> protective_stop_in_move;
  std::optional<double> ae_unplug_at_s;
  double ae_unplug_for_s = 0.0;
  bool no_ae = false;
  std::string ae_link;
  std::string teach_scripts_dir;
  double duration_s = 0.0;
  std::optional<int> tracker_port;  ///< serve the world's tracker over OpenIGTLink
};

/// The simulated user's taught poses as URScript moves, for rehearsing `aecal teach` against
/// aecal-sim (docs/user-guide.md "Rehearse on aecal-sim"): DIR/O.script, Px.script, Py.script
/// (one movel each, to send to the secondary interface) and DIR/offset.txt, the measured probe
/// offset for `aecal teach --offset` [mm].
void writeTeachScripts(aecal::sim_servers::SimController& controller, const std::string& dir) {
  aecal::sim::TaughtPoses taught;
  {
    std::lock_guard lk(controller.worldMutex());
    taught = controller.world().taught();
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    std::ofstream out(path, std::ios::trunc);
    out << text;
    if (!out.flush()) {
      throw aecal::IoError("--teach-scripts: cannot write '" + path + "'; check the folder");
    }
  };
  // Slow and gentle, as a hand on the pendant: 50 mm/s, 0.5 m/s^2.
  const std::pair<const char*, const Eigen::Isometry3d*> poses[] = {
      {"O.script", &taught.base_T_tool_O},
      {"Px.script", &taught.base_T_tool_Px},
      {"Py.script", &taught.base_T_tool_Py}};
  for (const auto& [name, pose] : poses) {
    write(name, aecal::ur::urscript::movelProgram(aecal::toUrPose(*pose), 0.5, 0.05));
  }
  const Eigen::Vector3d& o = taught.tool_t_image_offset;
  write("offset.txt", fmt::format("{:.3f},{:.3f},{:.3f}\n", o.x(), o.y(), o.z()));
}

aecal::sim::SimConfig loadConfig(const Args& a) {
  aecal::sim::SimConfig c;
  if (!a.config_path.empty()) c = aecal::bench::readSimConfig(a.config_path, "--config");
  c.seed = a.seed;
  if (a.ae_unplug_at_s) {
    c.faults.push_back(aecal::sim::Fault::byTime(aecal::sim::FaultKind::AeUnplugged,
                                                 *a.ae_unplug_at_s, a.ae_unplug_for_s));
  }
  return c;
}

std::uint16_t port(int p, const char* what) {
  if (p < 0 || p > 65535) {
    throw aecal::InvalidArgument(fmt::format("--{} {} is not a TCP port (0 = free port)", what, p));
  }
  return static_cast<std::uint16_t>(p);
}

int run(const Args& a) {
  using namespace aecal::sim_servers;
  SimControllerOptions copt = a.controller;
  copt.e_series = !a.cb3;
  copt.remote_control = !a.local_control;
  SimController controller(loadConfig(a), copt);
  if (a.protective_stop_at_s) controller.scheduleProtectiveStop(*a.protective_stop_at_s);
  if (a.protective_stop_in_move)
    controller.scheduleProtectiveStopInMove(*a.protective_stop_in_move);
  if (const auto w = aecal::nonLoopbackWarning("--bind", a.servers.bind_address,
                                               "the simulated robot (RTDE, URScript, dashboard)")) {
    fmt::print(stderr, "aecal-sim: {}\n", *w);
  }

  UrServersOptions sopt = a.servers;
  sopt.rtde_port = port(a.rtde_port, "rtde-port");
  sopt.primary_port = port(a.primary_port, "primary-port");
  sopt.secondary_port = port(a.secondary_port, "secondary-port");
  sopt.dashboard_port = port(a.dashboard_port, "dashboard-port");
  if (sopt.max_protocol_version != 1 && sopt.max_protocol_version != 2) {
    throw aecal::InvalidArgument(
        fmt::format("--rtde-max-protocol {} is not an RTDE protocol version; use 1 or 2",
                    sopt.max_protocol_version));
  }
  UrServers servers(controller, sopt);
  if (!a.teach_scripts_dir.empty()) writeTeachScripts(controller, a.teach_scripts_dir);

  fmt::print("aecal-sim: simulated UR5 ({}, RTDE up to {:.0f} Hz), time x{}, seed {}\n",
             a.cb3 ? "CB3" : "e-Series", controller.maxFrequencyHz(), copt.time_scale, a.seed);
  fmt::print("rtde_port={}\nprimary_port={}\nsecondary_port={}\ndashboard_port={}\n",
             servers.rtdePort(), servers.primaryPort(), servers.secondaryPort(),
             servers.dashboardPort());
#if AECAL_HAVE_SERIAL_AE
  std::unique_ptr<PtyAeServer> ae;
  if (!a.no_ae) {
    PtyAeServerOptions aopt;
    aopt.frame_rate_hz = controller.world().config().ae.frame_period_s > 0
                             ? copt.time_scale / controller.world().config().ae.frame_period_s
                             : 30.0;
    aopt.link_path = a.ae_link;
    // Called at the first plug (construction) and after every replug / unplug.
    aopt.on_plug = [](const std::string& path) {
      fmt::print("ae_pty={}\n", path.empty() ? "(unplugged)" : path);
      std::fflush(stdout);
    };
    // The simulated board's sensitivity command (docs/hardware.md "AE sensitivity command"):
    // served always; a reader that never sends one never sees an acknowledgement.
    const aecal::sim::AeConfig& board = controller.world().config().ae;
    aopt.sensitivity.enabled = true;
    aopt.sensitivity.min = board.sensitivity_min;
    aopt.sensitivity.max = board.sensitivity_max;
    aopt.sensitivity.step = board.sensitivity_step;
    aopt.sensitivity.nominal = board.sensitivity_nominal;
    aopt.sensitivity.decimals =
        board.sensitivity_step == std::floor(board.sensitivity_step) ? 0 : 3;
    aopt.set_sensitivity = [&controller](double level) {
      const std::lock_guard<std::recursive_mutex> lock(controller.worldMutex());
      controller.world().ae().setSensitivity(level);
    };
    // simAeSource advances the world to wall time before each frame, so a timed AE unplug ends
    // even when no RTDE client is driving the clock.
    ae = std::make_unique<PtyAeServer>(simAeSource(controller), aopt);
    if (!a.ae_link.empty()) fmt::print("ae_link={}\n", a.ae_link);
    ae->start();
  }
#else
  if (!a.no_ae) fmt::print("ae_pty=(not built: aecal::serial_ae missing)\n");
#endif
#if AECAL_HAVE_IGTL
  // The world's tracker as PlusServer would stream it (docs/collect.md "Tracked marker"): the
  // marker where the simulated arm is now, with the tracker model's noise, at its rate.
  std::unique_ptr<aecal::igtl::TrackerServer> tracker;
  if (a.tracker_port) {
    aecal::igtl::TrackerServerOptions topt;
    topt.host = sopt.bind_address;
    topt.port = port(*a.tracker_port, "tracker-port");
    {
      std::lock_guard lk(controller.worldMutex());
      topt.rate_hz = controller.world().config().tracker.rate_hz;
    }
    tracker = std::make_unique<aecal::igtl::TrackerServer>(
        [&controller]() -> std::optional<Eigen::Isometry3d> {
          std::lock_guard lk(controller.worldMutex());
          return controller.world().tracker().sampleNow().tracker_T_marker;
        },
        topt);
    fmt::print("tracker_port={}\n", tracker->port());
  }
#else
  if (a.tracker_port)
    throw aecal::InvalidArgument(
        "--tracker-port: this aecal-sim was built without OpenIGTLink; install "
        "libopenigtlink-dev and rebuild");
#endif
  if (!a.teach_scripts_dir.empty()) fmt::print("teach_scripts={}\n", a.teach_scripts_dir);
  fmt::print("ready\n");
  std::fflush(stdout);

  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  if (a.duration_s > 0) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(a.duration_s);
    ts.tv_nsec = static_cast<long>((a.duration_s - static_cast<double>(ts.tv_sec)) * 1e9);
    sigtimedwait(&set, nullptr, &ts);
  } else {
    int sig = 0;
    sigwait(&set, &sig);
  }
#if AECAL_HAVE_SERIAL_AE
  if (ae) ae->stop();
#endif
  servers.stop();
  const auto st = servers.rtdeStats();
  fmt::print("aecal-sim: stopped; {} RTDE connections, {} data packages, {} programs run\n",
             st.connections, st.data_packages, controller.programsAccepted());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Block the stop signals before any thread starts, so only sigwait() receives them.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);

  Args a;
  CLI::App app{
      "aecal-sim: a simulated UR5 with a probe over a water tank and an Active Echo board,\n"
      "served on the real interfaces: RTDE (protocol v1/v2), the primary and secondary client\n"
      "interfaces (robot state packages; URScript programs with moves, RTDE registers, if,\n"
      "while, threads), the dashboard server, and the AE board on a pseudo-terminal.\n"
      "Port 0 picks a free port; the chosen ports are printed as key=value lines, then\n"
      "'ready'. Times are simulated seconds since start. A --bind outside 127.0.0.0/8 and ::1\n"
      "warns: nothing here authenticates anyone (docs/hardware.md).",
      "aecal-sim"};
  app.add_option("--bind", a.servers.bind_address,
                 "Address to listen on (keep the loopback default)")
      ->capture_default_str();
  app.add_option("--rtde-port", a.rtde_port, "RTDE port (0 = free)")->capture_default_str();
  app.add_option("--primary-port", a.primary_port,
                 "Primary client interface port (robot state at 10 Hz, URScript in)")
      ->capture_default_str();
  app.add_option("--secondary-port", a.secondary_port,
                 "Secondary client interface port (robot state at 10 Hz, URScript in)")
      ->capture_default_str();
  app.add_option("--dashboard-port", a.dashboard_port, "Dashboard server port")
      ->capture_default_str();
  app.add_option("--time-scale", a.controller.time_scale,
                 "Simulated seconds per wall second, (0, 100]")
      ->capture_default_str();
  app.add_flag("--cb3", a.cb3, "Behave as a CB3 controller (URControl 3.x, RTDE <= 125 Hz)");
  app.add_option("--rtde-max-protocol", a.servers.max_protocol_version,
                 "Highest RTDE protocol version accepted (1 = an old controller: clients must "
                 "fall back)")
      ->capture_default_str();
  app.add_flag("--local-control", a.local_control,
               "Not in remote control: programs on the client interfaces are ignored");
  app.add_option("--unlock-delay", a.controller.unlock_delay_s,
                 "Seconds after a protective stop before 'unlock protective stop' succeeds")
      ->capture_default_str();
  app.add_option("--seed", a.seed, "Random seed of the simulated world")->capture_default_str();
  app.add_option("--config", a.config_path, "Simulator parameters (JSON; see aecal simulate)");
  app.add_option("--programs", a.controller.programs_dir,
                 "Directory of programs for the dashboard's 'load NAME.urp': it runs "
                 "NAME.script (URScript) from here; without it every NAME.urp loads as a "
                 "program that waits until stopped");
  app.add_option("--protective-stop-at", a.protective_stop_at_s,
                 "Fault: protective stop at this simulated time [s] (in a move or between "
                 "moves; the first RTDE package stamped at or after it shows the stop)");
  app.add_option("--protective-stop-in-move", a.protective_stop_in_move,
                 "Fault: protective stop halfway through the N-th move (1 = the first program's "
                 "move): the same move whatever the wall-clock timing")
      ->check(aecal::cli::positiveNumber());
  app.add_option("--drop-rtde-at", a.servers.drop_rtde_at_s,
                 "Fault: close every RTDE connection at this simulated time [s]");
  app.add_option("--ae-unplug-at", a.ae_unplug_at_s, "Fault: unplug the AE board at [s]");
  app.add_option("--ae-unplug-for", a.ae_unplug_for_s, "... for this long [s] (0 = for good)")
      ->capture_default_str();
  app.add_flag("--no-ae", a.no_ae, "Do not serve the AE board");
  app.add_option("--ae-link", a.ae_link,
                 "Keep a symlink at this path pointing to the AE pty (stable name across replugs)");
  app.add_option("--teach-scripts", a.teach_scripts_dir,
                 "Write O.script, Px.script, Py.script (URScript moves to the simulated user's "
                 "taught poses)\nand offset.txt (the measured probe offset x,y,z [mm]) into "
                 "DIR, to rehearse 'aecal teach'\n(docs/user-guide.md, \"Rehearse on aecal-sim\")")
      ->type_name("DIR");
  app.add_option("--tracker-port", a.tracker_port,
                 "Serve the simulated tracker's marker pose (TRANSFORM ProbeToTracker, as "
                 "PlusServer)\non this OpenIGTLink port (0 = free), for 'aecal collect --tracker "
                 "127.0.0.1:PORT'");
  app.add_option("--duration", a.duration_s,
                 "Exit after this many wall seconds (0 = run until "
                 "SIGINT/SIGTERM)")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return run(a);
  } catch (const aecal::Error& e) {
    std::fflush(stdout);
    fmt::print(stderr, "aecal-sim: error: {}\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    fmt::print(stderr, "aecal-sim: internal error: {}\n", e.what());
    return 1;
  }
}
