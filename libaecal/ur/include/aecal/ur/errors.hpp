#pragma once
/// \file
/// Faults specific to the UR adapter, all in the aecal::Error family.

#include <string>
#include <utility>

#include "aecal/core/error.hpp"

namespace aecal::ur {

/// The controller sent bytes that are not a valid package (size field below the 3-byte header,
/// larger than the client accepts, a payload that does not match the negotiated recipe, a reply
/// of the wrong length). The byte stream cannot be resynchronised after this, so the connection
/// is closed; reconnect to recover.
class ProtocolError : public IoError {
 public:
  using IoError::IoError;
};

/// The controller refused one field of an RTDE output recipe: "NOT_FOUND" (no such variable in
/// this controller version) or "IN_USE" (another client owns it). Names the field.
class RtdeSetupError : public IoError {
 public:
  RtdeSetupError(std::string field, std::string reason, const std::string& what)
      : IoError(what), field_(std::move(field)), reason_(std::move(reason)) {}
  /// The recipe variable the controller refused, e.g. "actual_TCP_speed".
  const std::string& field() const noexcept { return field_; }
  /// The controller's token: "NOT_FOUND", "IN_USE", or "UNKNOWN_TYPE".
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string field_;
  std::string reason_;
};

}  // namespace aecal::ur
