#include "aecal/sim_servers/primary_interface.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <numbers>

#include "aecal/sim_servers/ur5_kinematics.hpp"

namespace aecal::sim_servers::primary {
namespace {

/// Big-endian writer.
class Writer {
 public:
  template <typename T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::little) {
      for (std::size_t i = sizeof(T); i-- > 0;) out.push_back(b[i]);
    } else {
      out.insert(out.end(), b, b + sizeof(T));
    }
  }
  void text(const std::string& s) { out.insert(out.end(), s.begin(), s.end()); }
  /// Open a package or sub-package: a size placeholder and the type; close() fills the size.
  std::size_t open(std::uint8_t type) {
    const std::size_t at = out.size();
    put<std::int32_t>(0);
    put<std::uint8_t>(type);
    return at;
  }
  void close(std::size_t at) {
    const auto n = static_cast<std::uint32_t>(out.size() - at);
    for (int i = 0; i < 4; ++i)
      out[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (24 - 8 * i));
  }
  std::vector<std::uint8_t> out;
};

std::uint64_t millis(double t_s) { return static_cast<std::uint64_t>(std::llround(t_s * 1000.0)); }

void robotModeData(Writer& w, const ControllerSnapshot& s) {
  namespace rt = ur::rtde;
  const auto at = w.open(kRobotModeData);
  w.put<std::uint64_t>(millis(s.t_s));
  w.put<std::uint8_t>(0);  // is_real_robot_connected: a simulator, as URSim reports
  w.put<std::uint8_t>(0);  // is_real_robot_enabled
  w.put<std::uint8_t>(s.robot_mode != rt::robot_mode::kPowerOff ? 1 : 0);
  w.put<std::uint8_t>((s.safety_status_bits & (rt::safety_bit::kEmergencyStopped |
                                               rt::safety_bit::kRobotEmergencyStopped)) != 0);
  w.put<std::uint8_t>((s.safety_status_bits & rt::safety_bit::kProtectiveStopped) != 0);
  w.put<std::uint8_t>(s.runtime_state == rt::runtime_state::kPlaying ? 1 : 0);
  w.put<std::uint8_t>(s.runtime_state == rt::runtime_state::kPaused ? 1 : 0);
  w.put<std::int8_t>(static_cast<std::int8_t>(s.robot_mode));
  w.put<std::uint8_t>(0);                  // control mode: position
  w.put<double>(s.speed_slider_fraction);  // target speed fraction
  w.put<double>(s.speed_slider_fraction);  // speed scaling (no trajectory limiting)
  w.put<double>(1.0);                      // target speed fraction limit
  w.put<std::uint8_t>(0);                  // reserved
  w.close(at);
}

void jointData(Writer& w, const ControllerSnapshot& s) {
  // Joint modes of UR's client interface: 239 power off, 250 idle (brakes on), 253 running.
  const std::uint8_t mode = s.robot_mode == ur::rtde::robot_mode::kRunning    ? 253
                            : s.robot_mode == ur::rtde::robot_mode::kPowerOff ? 239
                                                                              : 250;
  const auto at = w.open(kJointData);
  for (double q : s.actual_q) {
    w.put<double>(q);     // q_actual
    w.put<double>(q);     // q_target
    w.put<double>(0.0);   // qd_actual (joint speeds are not modelled)
    w.put<float>(0.0f);   // I_actual [A]
    w.put<float>(48.0f);  // V_actual [V]
    w.put<float>(30.0f);  // T_motor [deg C]
    w.put<float>(0.0f);   // T_micro (obsolete)
    w.put<std::uint8_t>(mode);
  }
  w.close(at);
}

void cartesianInfo(Writer& w, const ControllerSnapshot& s) {
  const auto at = w.open(kCartesianInfo);
  for (double x : s.actual_tcp_pose) w.put<double>(x);
  for (int i = 0; i < 6; ++i) w.put<double>(0.0);  // TCP offset: the simulator has none
  w.close(at);
}

void dhTables(Writer& w) {
  for (int i = 0; i < 6; ++i) w.put<double>(0.0);         // dh_theta (calibration)
  for (double a : kUr5DhA) w.put<double>(a / 1000.0);     // [m]
  for (double d : kUr5DhD) w.put<double>(d / 1000.0);     // [m]
  for (double alpha : kUr5DhAlpha) w.put<double>(alpha);  // [rad]
}

void kinematicsInfo(Writer& w) {
  const auto at = w.open(kKinematicsInfo);
  for (int i = 0; i < 6; ++i) w.put<std::uint32_t>(0xaecau);  // checksums
  // URCL's order: theta, a, d, alpha (dhTables writes theta first too).
  dhTables(w);
  w.put<std::uint32_t>(0);  // calibration status
  w.close(at);
}

void configurationData(Writer& w) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const auto at = w.open(kConfigurationData);
  for (int i = 0; i < 6; ++i) {
    w.put<double>(-kTwoPi);  // joint min limit [rad]
    w.put<double>(kTwoPi);   // joint max limit
  }
  for (int i = 0; i < 6; ++i) {
    w.put<double>(std::numbers::pi);  // joint max speed [rad/s]
    w.put<double>(40.0);              // joint max acceleration [rad/s^2]
  }
  w.put<double>(1.05);  // v_joint_default [rad/s] (URScript movej default)
  w.put<double>(1.4);   // a_joint_default [rad/s^2]
  w.put<double>(0.25);  // v_tool_default [m/s] (movel default)
  w.put<double>(1.2);   // a_tool_default [m/s^2]
  w.put<double>(0.0);   // eq_radius [m]
  // Configuration data's order is a, d, alpha, theta.
  for (double a : kUr5DhA) w.put<double>(a / 1000.0);
  for (double d : kUr5DhD) w.put<double>(d / 1000.0);
  for (double alpha : kUr5DhAlpha) w.put<double>(alpha);
  for (int i = 0; i < 6; ++i) w.put<double>(0.0);
  w.put<std::int32_t>(3);  // masterboard version
  w.put<std::int32_t>(0);  // controller box type
  w.put<std::int32_t>(kRobotTypeUr5);
  w.put<std::int32_t>(0);  // robot sub type
  w.close(at);
}

void messageHeader(Writer& w, double t_s, std::uint8_t type) {
  w.put<std::uint64_t>(millis(t_s));
  w.put<std::int8_t>(kSourceController);
  w.put<std::uint8_t>(type);
}

}  // namespace

std::vector<std::uint8_t> versionMessage(const ur::rtde::ControllerVersion& v, double t_s) {
  Writer w;
  const auto at = w.open(kRobotMessage);
  messageHeader(w, t_s, kVersionMessage);
  const std::string name = "URControl";
  w.put<std::int8_t>(static_cast<std::int8_t>(name.size()));
  w.text(name);
  w.put<std::uint8_t>(static_cast<std::uint8_t>(v.major));
  w.put<std::uint8_t>(static_cast<std::uint8_t>(v.minor));
  w.put<std::int32_t>(static_cast<std::int32_t>(v.bugfix));
  w.put<std::int32_t>(static_cast<std::int32_t>(v.build));
  w.text("aecal simulator");
  w.close(at);
  return w.out;
}

std::vector<std::uint8_t> robotStatePackage(const ControllerSnapshot& s, bool first) {
  Writer w;
  const auto at = w.open(kRobotState);
  robotModeData(w, s);
  jointData(w, s);
  cartesianInfo(w, s);
  if (first) {
    kinematicsInfo(w);
    configurationData(w);
  }
  w.close(at);
  return w.out;
}

std::vector<std::uint8_t> textMessage(const std::string& text, double t_s) {
  Writer w;
  const auto at = w.open(kRobotMessage);
  messageHeader(w, t_s, kTextMessage);
  w.text(text.substr(0, 4000));
  w.close(at);
  return w.out;
}

}  // namespace aecal::sim_servers::primary
