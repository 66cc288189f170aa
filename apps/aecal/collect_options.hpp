#pragma once
// The command line of `aecal collect`: its options, their help and the footer. Header-only (the
// CLI's CMake globs only cmd_*.cpp); included by cmd_collect.cpp and the collect_*.hpp helpers.
// User guide: docs/collect.md.

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "aecal/bench/devices.hpp"
#include "aecal/bench/world.hpp"
#include "aecal/collect/engine.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/result.hpp"
#include "aecal_cli/number_checks.hpp"
#include "commands.hpp"
#include "gate_cli.hpp"

namespace aecal::cli {

struct CollectArgs {
  std::string sim_config;
  aecal::bench::HardwareEndpoints hardware;
  std::string teach;
  std::string protocol;
  std::string strategy = "fast";
  std::string ae_sensitivity = "auto";  ///< --ae-sensitivity auto|fixed:LEVEL|off
  std::string journal;
  std::string resume;
  std::optional<std::uint64_t> seed;
  std::string output = "result.json";
  std::string dataset;
  std::vector<double> workspace;
  std::optional<double> sos_m_per_s;
  std::optional<double> water_temperature_c;
  bool quiet = false;
  bool manual = false;
  std::optional<double> target_sigma_mm;  ///< adaptive protocol: stop at this corner sigma
  std::optional<std::size_t> budget;      ///< adaptive protocol: most observations
  std::optional<int> igtl_port;           ///< OpenIGTLink live view
  std::string igtl_host = "127.0.0.1";
  double igtl_rate_hz = 30.0;     ///< most messages per second per device
  std::string pace;               ///< --pace real|N: simulated runs at (N x) real time
  std::vector<int> skip_targets;  ///< --resume: targets to give up on (1-based)
  bool baud_given = false;        ///< --baud on this command line (else the journal's)
  std::optional<double> ae_latency_s;  ///< --ae-latency: CollectOptions::ae_latency_s
  std::optional<double> sweep_sd_mm;   ///< --sweep-sd-mm: SearchOptions::fast_sweep_sd_mm
  aecal::GateCriteria gate;       ///< the quality gate's bounds (gate_cli.hpp)

  bool hardwareRequested() const {
    return !hardware.robot_host.empty() || !hardware.ae_device.empty();
  }
};

inline std::string collectFooter() {
  return "Runs on the simulator unless --robot/--ae are given; real hardware also needs\n"
         "--teach FILE (from 'aecal teach') and --water-temp or --sos. The journal (default:\n"
         "next to -o, <stem>.journal.jsonl) receives every observation as it is recorded;\n"
         "after a pause (protective stop, lost connection, AE silent, AE not found, Ctrl-C)\n"
         "continue with 'aecal collect --resume JOURNAL -o result.json'. Exit status: 0 done,\n"
         "1 paused or an error (the message says what to do), 3 unobservable data, 5 collected\n"
         "and solved but not usable by the quality gate (--max-corner-sigma ...; the result is\n"
         "written, marked not usable), 130 Ctrl-C. Guide: docs/collect.md.\n"
         "Example (hardware): aecal collect --robot 192.168.1.10 --ae /dev/ttyUSB0 \\\n"
         "  --teach teach.json --water-temp 21.5 --protocol quick -o run1/result.json\n"
         "With a tracked marker on the probe, add --tracker 192.168.1.20 (PlusServer) or, on\n"
         "the simulator, --tracker sim (docs/collect.md 'Tracked marker').";
}

inline void addHardwareOptions(CLI::App* sub, CollectArgs& a) {
  sub->add_option("--robot", a.hardware.robot_host,
                  "Real UR controller: HOST or HOST:RTDE_PORT (with --ae and --teach)");
  sub->add_option("--ae", a.hardware.ae_device,
                  "Real AE board serial device, e.g. /dev/serial/by-id/usb-... (with --robot)");
  sub->add_option("--teach", a.teach,
                  "Teach file with the taught poses O, Px, Py, the probe offset and, on "
                  "hardware, the probe geometry (from 'aecal teach'; docs/formats.md)");
  sub->add_option("--rtde-port", a.hardware.rtde_port, "RTDE port (default 30004)");
  sub->add_option("--secondary-port", a.hardware.secondary_port,
                  "URScript secondary interface port (default 30002)");
  sub->add_option("--dashboard-port", a.hardware.dashboard_port,
                  "Dashboard server port (default 29999)");
  sub->add_option("--baud", a.hardware.baud, "AE board line speed [baud]")->capture_default_str();
  sub->add_option("--ae-latency", a.ae_latency_s,
                  "Hardware sweeps: how long before its receipt an AE reading saw the AE [s]; "
                  "each reading taken while the arm moves is paired with the robot's pose that "
                  "much earlier (at 8 mm/s, 1 ms is 0.008 mm of mid-plane). Default: half the "
                  "measured frame period plus the line time of one 20-byte reading at --baud "
                  "(18.4 ms at 30 Hz and 115200 baud). A USB serial adapter's latency timer "
                  "(FTDI: 16 ms unless set to 1) adds to it. How to measure it: "
                  "docs/hardware.md 'Search while moving on a UR'")
      ->type_name("S");
  sub->add_option("--ae-sensitivity-command", a.hardware.ae_sensitivity_command,
                  "The AE board's sensitivity command, COMMAND,ACK,MIN,MAX,STEP,NOMINAL (e.g. "
                  "SENS,OK,0,20,1,10: sends 'SENS 14', expects 'OK 14'; ACK may be empty); "
                  "default: the board has none, nothing is sent (docs/hardware.md)")
      ->type_name("SPEC");
}

/// --ae-latency into `opt` (CollectOptions::ae_latency_s), and on hardware the default
/// latency's line time at the run's baud rate (the journal's when resuming). InvalidArgument
/// for a latency that is not a number of seconds.
inline void applyAeLatency(const CollectArgs& a, bench::CollectWorld& world,
                           collect::CollectOptions& opt) {
  if (a.ae_latency_s) {
    if (!std::isfinite(*a.ae_latency_s) || std::abs(*a.ae_latency_s) > 1.0)
      throw InvalidArgument(fmt::format(
          "--ae-latency {}: give the AE reading's latency in seconds, e.g. 0.018 (at most 1 s "
          "either way)",
          *a.ae_latency_s));
    opt.ae_latency_s = *a.ae_latency_s;
  }
  if (world.simWorld() != nullptr) return;
  const nlohmann::json context = world.context();
  if (context.contains("baud") && context.at("baud").is_number() &&
      context.at("baud").get<double>() > 0)
    opt.ae_line_s = collect::aeLineTimeS(context.at("baud").get<double>());
}

/// The tracked marker (docs/collect.md "Tracked marker").
inline void addTrackerOptions(CLI::App* sub, CollectArgs& a) {
  sub->add_option("--tracker", a.hardware.tracker,
                  "Tracked marker on the probe: the tracker's OpenIGTLink server HOST[:PORT] "
                  "(PlusServer; port 18944 unless given; igtl://HOST[:PORT] too), or 'sim' on "
                  "the simulator. Every observation then records the marker's pose (marker -> "
                  "tracker) averaged while the arm is still, in the data set and the journal")
      ->type_name("HOST[:PORT]|sim");
  sub->add_option("--tracker-tool", a.hardware.tracker_tool,
                  "Device name of the marker's TRANSFORM messages in the tracker's stream "
                  "(PlusServer: <Tool>To<Reference>)")
      ->capture_default_str();
}

/// Every option of `aecal collect` on `sub`, stored in `a`.
inline void addCollectOptions(CLI::App* sub, CollectArgs& a) {
  sub->add_option("--sim", a.sim_config,
                  "Use the simulated world (the default), optionally with a simulator "
                  "config JSON (see 'aecal simulate --print-config')")
      ->expected(0, 1);
  addHardwareOptions(sub, a);
  addTrackerOptions(sub, a);
  aecal::cli::addGateOptions(sub, a.gate);
  sub->add_option("--protocol", a.protocol,
                  "REQUIRED (unless --resume or --manual): named protocol (quick: 14 "
                  "targets, full: 40, wide: quick at +-45 deg, adaptive: next-best-pose, "
                  "stops at --target-sigma or --budget) or a protocol JSON file")
      ->type_name("NAME|FILE");
  sub->add_option("--target-sigma", a.target_sigma_mm,
                  "Adaptive protocol: stop once the largest predicted image-corner 1-sigma "
                  "is at or below this [mm] (default 0.3)");
  sub->add_option("--budget", a.budget,
                  "Adaptive protocol: most observations, bootstrap included (default 14)");
  sub->add_option("--igtl-port", a.igtl_port,
                  "Serve an OpenIGTLink live view for 3D Slicer on this port (e.g. 18944; "
                  "0 picks a free one): the live pose, the current X and the AE");
  sub->add_option("--igtl-host", a.igtl_host, "Address the live view listens on")
      ->capture_default_str();
  sub->add_option("--igtl-rate", a.igtl_rate_hz,
                  "Live view: most messages per second per device [Hz]; faster updates (a "
                  "500 Hz pose stream) are coalesced, always ending on the latest value")
      ->type_name("HZ")
      ->capture_default_str();
  sub->add_option("--pace", a.pace,
                  "Simulator with --igtl-port: run at real time ('real') or N times it on "
                  "the simulated clock, so a viewer sees the probe move (default: as fast "
                  "as the computer can, a fraction of a second)")
      ->type_name("real|N");
  sub->add_option("--strategy", a.strategy,
                  "Mid-plane search: fast (default: Gaussian beam fit) or paper (the "
                  "paper's halving steps)")
      ->check(CLI::IsMember({"fast", "paper"}))
      ->capture_default_str();
  sub->add_option("--sweep-sd-mm", a.sweep_sd_mm,
                  "Fast search sweeping on a robot that reads while it moves: the peak fit's "
                  "standard deviation from the counting noise every search must reach [mm]. "
                  "Smaller is slower and holds the worst observation closer to the mid-plane: "
                  "on the simulator's full protocol 0.04 (the default) takes 1.83 s per "
                  "observation, and with a bright AE (gain 2) 0.03 keeps the worst of 4000 "
                  "observations under 0.1 mm at 1.60 s (docs/benchmarks.md 'Collection'). Not "
                  "journaled: the resume command a pause prints includes it")
      ->type_name("MM")
      ->check(aecal::cli::positiveNumber());
  sub->add_option("--ae-sensitivity", a.ae_sensitivity,
                  "Who sets the AE board's sensitivity: auto (raise it where TC is low or 0, "
                  "as at large angles, lower it near saturation; nothing on a board without "
                  "the command), fixed:LEVEL (once, in the board's units) or off (by hand; a "
                  "pause asks for it). Recorded with every observation (docs/collect.md)")
      ->type_name("auto|fixed:LEVEL|off")
      ->capture_default_str();
  sub->add_option("--journal", a.journal,
                  "Journal file to create (must not exist; default <output stem>.journal.jsonl)");
  sub->add_option("--resume", a.resume,
                  "Continue the run recorded in this journal (protocol, strategy, teach "
                  "and world come from it); a complete journal is solved, not changed");
  sub->add_option("--skip-target", a.skip_targets,
                  "With --resume: give up on target N (as a pause prints it, 'target N of "
                  "M'), e.g. one the robot cannot reach; recorded in the journal")
      ->delimiter(',');
  sub->add_option("--seed", a.seed, "Seed of the simulated world (default: the config's, 1)");
  sub->add_option("--dataset", a.dataset,
                  "Data set to write (.csv + sidecar or .json; default <output stem>.data.csv)");
  sub->add_option("--workspace", a.workspace,
                  "Tooltip workspace box xmin,ymin,zmin,xmax,ymax,zmax [mm]; moves outside "
                  "are refused before sending")
      ->delimiter(',');
  sub->add_option("--sos", a.sos_m_per_s,
                  "Speed of sound for localising the AE [m/s] (default: from the water "
                  "temperature)");
  sub->add_option("--water-temp", a.water_temperature_c,
                  "Water temperature [deg C] for the speed of sound (default on the "
                  "simulator: the simulated water's; required on hardware unless --sos)");
  sub->add_flag("--manual", a.manual,
                "Manual mode (the paper's baseline): you place the arm, watch the TC "
                "meter and press Enter to record; u undo, q finish and solve. On the "
                "simulator jog keys move the arm: x/X y/Y z/Z -/+1 mm along image x, y, z; "
                "i/I j/J k/K -/+2 deg about them; + / - double / halve the steps");
  sub->add_flag("-q,--quiet", a.quiet, "No progress line");
  sub->add_option("-o,--output", a.output, "Result JSON to write")->capture_default_str();
  sub->footer(collectFooter());
}

}  // namespace aecal::cli
