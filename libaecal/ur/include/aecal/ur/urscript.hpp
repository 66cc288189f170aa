#pragma once
/// \file
/// URScript programs the adapter sends to the secondary interface (TCP 30002), and the client
/// that sends them. Every number in a program is formatted here from a validated, finite double
/// (never copied from a user string), in fixed notation, so a program is always well-formed.

#include <chrono>
#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace aecal::ur {

namespace urscript {
inline constexpr std::uint16_t kSecondaryPort = 30002;

/// `x` in fixed notation with 6 decimals ("0.123457", "-1.500000"): 1 um for metres, 1 urad
/// for radians. Throws InvalidArgument naming `what` if `x` is not finite or |x| > max_abs.
std::string number(double x, const char* what, double max_abs);

/// The move program:
///
///     def aecal_move():
///       movel(p[x, y, z, rx, ry, rz], a=A, v=V)
///     end
///
/// pose_m_rotvec = (x, y, z) [m] and rotation vector (rx, ry, rz) [rad] of base_T_tool (UR
/// convention, see core/ur_pose.hpp), a [m/s^2] and v [m/s] (for a pure rotation UR reads them
/// as rad/s^2 and rad/s). Limits: |x|,|y|,|z| <= 10 m, |rotation vector| <= 2 pi,
/// 0 < a <= 20, 0 < v <= 3; InvalidArgument otherwise.
std::string movelProgram(const Eigen::Matrix<double, 6, 1>& pose_m_rotvec, double accel_m_per_s2,
                         double speed_m_per_s);

/// `def aecal_stop():\n  stopl(A)\nend\n`: decelerate the tool at A [m/s^2] (0 < A <= 20).
std::string stoplProgram(double accel_m_per_s2);
}  // namespace urscript

/// Sends one URScript program per connection to the secondary interface: connect, write,
/// close. The controller compiles and runs a program received this way at once, replacing any
/// running program; it needs remote control mode on e-Series.
class ScriptClient {
 public:
  ScriptClient(std::string host, std::uint16_t port = urscript::kSecondaryPort,
               std::chrono::milliseconds timeout = std::chrono::milliseconds(2000));
  /// Send `program` (must end with '\n', printable ASCII/newlines only: InvalidArgument).
  /// ConnectionError / TimeoutError naming the interface.
  void send(const std::string& program);
  /// "UR secondary interface at 127.0.0.1:30002".
  std::string name() const;

 private:
  std::string host_;
  std::uint16_t port_;
  std::chrono::milliseconds timeout_;
};

}  // namespace aecal::ur
