#include "aecal/ur/urscript.hpp"

#include <charconv>
#include <cmath>
#include <numbers>

#include "aecal/core/error.hpp"
#include "tcp.hpp"

namespace aecal::ur {
namespace urscript {

std::string number(double x, const char* what, double max_abs) {
  if (!std::isfinite(x) || std::abs(x) > max_abs) {
    throw InvalidArgument(std::string("URScript value ") + what + " = " + std::to_string(x) +
                          " is not a finite number within +-" + std::to_string(max_abs));
  }
  // |x| <= max_abs keeps the fixed-notation text short; 64 bytes is ample.
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::fixed, 6);
  std::string s(buf, res.ptr);
  if (s == "-0.000000") s = "0.000000";
  return s;
}

namespace {
void requirePositive(double x, const char* what, double max) {
  if (!std::isfinite(x) || x <= 0 || x > max) {
    throw InvalidArgument(std::string("URScript ") + what + " = " + std::to_string(x) +
                          " must be in (0, " + std::to_string(max) + "]");
  }
}
}  // namespace

std::string movelProgram(const Eigen::Matrix<double, 6, 1>& pose_m_rotvec, double accel_m_per_s2,
                         double speed_m_per_s) {
  static const char* kNames[6] = {"x [m]", "y [m]", "z [m]", "rx [rad]", "ry [rad]", "rz [rad]"};
  requirePositive(accel_m_per_s2, "movel a [m/s^2]", 20.0);
  requirePositive(speed_m_per_s, "movel v [m/s]", 3.0);
  const double angle = pose_m_rotvec.tail<3>().norm();
  if (!(angle <= 2 * std::numbers::pi)) {
    throw InvalidArgument("URScript rotation vector norm " + std::to_string(angle) +
                          " rad exceeds 2 pi");
  }
  std::string p = "p[";
  for (int i = 0; i < 6; ++i) {
    if (i > 0) p += ", ";
    p += number(pose_m_rotvec[i], kNames[i], i < 3 ? 10.0 : 2 * std::numbers::pi);
  }
  p += "]";
  return "def aecal_move():\n  movel(" + p + ", a=" + number(accel_m_per_s2, "a", 20.0) +
         ", v=" + number(speed_m_per_s, "v", 3.0) + ")\nend\n";
}

std::string stoplProgram(double accel_m_per_s2) {
  requirePositive(accel_m_per_s2, "stopl a [m/s^2]", 20.0);
  return "def aecal_stop():\n  stopl(" + number(accel_m_per_s2, "a", 20.0) + ")\nend\n";
}

}  // namespace urscript

ScriptClient::ScriptClient(std::string host, std::uint16_t port, std::chrono::milliseconds timeout)
    : host_(std::move(host)), port_(port), timeout_(timeout) {}

void ScriptClient::send(const std::string& program) {
  if (program.empty() || program.back() != '\n') {
    throw InvalidArgument("URScript program must end with a newline");
  }
  for (char c : program) {
    if (c != '\n' && (c < 0x20 || c > 0x7e)) {
      throw InvalidArgument("URScript program contains a non-printable character (code " +
                            std::to_string(static_cast<int>(static_cast<unsigned char>(c))) + ")");
    }
  }
  detail::TimedTcp tcp(name());
  tcp.connect(host_, port_, timeout_);
  tcp.writeAll(program, timeout_);
  tcp.finish(std::chrono::milliseconds(200));
}

std::string ScriptClient::name() const {
  return "UR secondary interface at " + host_ + ":" + std::to_string(port_);
}

}  // namespace aecal::ur
