// libFuzzer: arbitrary bytes as an RTDE stream from the controller. Every package the decoder
// yields goes through the parser a client would apply to it; the only acceptable failures are
// aecal::Error exceptions (never a crash, an overread or a hang).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "aecal/core/error.hpp"
#include "aecal/ur/rtde_protocol.hpp"

using namespace aecal::ur;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The first byte selects the protocol version, as negotiation would.
  if (size < 1) return 0;
  const int version = (data[0] & 1) ? 2 : 1;
  const std::span<const std::uint8_t> bytes(data + 1, size - 1);
  static const std::vector<std::string> names{"timestamp",  "actual_TCP_pose",    "actual_q",
                                              "robot_mode", "safety_status_bits", "runtime_state"};
  rtde::Recipe recipe;
  recipe.id = 1;
  recipe.names = names;
  recipe.types = {rtde::FieldType::Double, rtde::FieldType::Vector6d, rtde::FieldType::Vector6d,
                  rtde::FieldType::Int32,  rtde::FieldType::Uint32,   rtde::FieldType::Uint32};
  rtde::FrameDecoder decoder;
  // Feed in two chunks to exercise reassembly.
  const std::size_t half = bytes.size() / 2;
  try {
    decoder.feed(bytes.subspan(0, half));
    for (int pass = 0; pass < 2; ++pass) {
      while (auto pkg = decoder.next()) {
        try {
          switch (static_cast<rtde::PackageType>(pkg->type)) {
            case rtde::PackageType::DataPackage:
              rtde::parseDataPackage(pkg->payload, version, recipe);
              break;
            case rtde::PackageType::SetupOutputs:
              rtde::parseSetupOutputsReply(pkg->payload, version, names);
              rtde::parseSetupOutputsRequest(pkg->payload, version);
              break;
            case rtde::PackageType::GetUrControlVersion:
              rtde::parseControllerVersion(pkg->payload);
              break;
            case rtde::PackageType::TextMessage:
              rtde::parseTextMessage(pkg->payload, version);
              break;
            case rtde::PackageType::RequestProtocolVersion:
              rtde::parseProtocolVersionRequest(pkg->payload);
              rtde::parseAcceptedReply(pkg->payload, "fuzz");
              break;
            default:
              rtde::parseAcceptedReply(pkg->payload, "fuzz");
              break;
          }
        } catch (const aecal::Error&) {
        }
      }
      if (pass == 0) decoder.feed(bytes.subspan(half));
    }
  } catch (const aecal::Error&) {
  }
  return 0;
}
