// libFuzzer: arbitrary bytes as a dashboard server reply line, through every reply parser.
// Acceptable failures are aecal::Error exceptions only.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "aecal/core/error.hpp"
#include "aecal/ur/dashboard.hpp"

using namespace aecal::ur;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  try {
    dashboard::parseRobotModeReply(line);
  } catch (const aecal::Error&) {
  }
  try {
    dashboard::parseSafetyStatusReply(line);
  } catch (const aecal::Error&) {
  }
  try {
    dashboard::parseRemoteControlReply(line);
  } catch (const aecal::Error&) {
  }
  dashboard::parseUnlockProtectiveStopReply(line);
  return 0;
}
