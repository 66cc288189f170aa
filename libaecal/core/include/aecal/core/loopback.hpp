#pragma once
/// \file
/// Is a listening address loopback-only? The servers libaecal starts (aecal-sim's robot and AE
/// interfaces, aecal collect's live view) are meant for 127.0.0.1; docs/hardware.md says why a
/// server bound elsewhere is a risk and how to mean it.

#include <arpa/inet.h>

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace aecal {

/// True for "localhost", an IPv4 address in 127.0.0.0/8 and "::1" (also as ::ffff:127.x.y.z).
inline bool isLoopbackAddress(std::string_view address) {
  if (address == "localhost") return true;
  const std::string a(address);
  std::array<unsigned char, 16> b{};
  if (inet_pton(AF_INET, a.c_str(), b.data()) == 1) return b[0] == 127;
  if (inet_pton(AF_INET6, a.c_str(), b.data()) == 1) {
    bool zero10 = true;
    for (int i = 0; i < 10; ++i) zero10 = zero10 && b[static_cast<std::size_t>(i)] == 0;
    const bool v6_loopback =
        zero10 && b[10] == 0 && b[11] == 0 && b[12] == 0 && b[13] == 0 && b[14] == 0 && b[15] == 1;
    const bool v4_mapped = zero10 && b[10] == 0xff && b[11] == 0xff && b[12] == 127;
    return v6_loopback || v4_mapped;
  }
  return false;
}

/// The warning to print when `option` (e.g. "--bind") listens on the non-loopback `address`
/// for `what` (e.g. "the simulated robot's interfaces"); std::nullopt for a loopback address.
inline std::optional<std::string> nonLoopbackWarning(std::string_view option,
                                                     std::string_view address,
                                                     std::string_view what) {
  if (isLoopbackAddress(address)) return std::nullopt;
  return "warning: " + std::string(option) + " " + std::string(address) +
         " is not a loopback address: " + std::string(what) +
         " will accept connections from other machines, with no authentication. Use 127.0.0.1 "
         "unless the network is yours and you mean it (docs/hardware.md, \"Listening "
         "addresses\").";
}

}  // namespace aecal
