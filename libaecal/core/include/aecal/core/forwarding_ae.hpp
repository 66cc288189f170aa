#pragma once
/// \file
/// An AeSensor that forwards every call to another: the base of the AE decorators that observe
/// or change a few calls and pass the rest through unchanged (igtl's PacedAe, the benchmarks'
/// metering and counting AEs), as ForwardingRobot is for robots. The sensitivity calls are
/// forwarded too, so a decorated board keeps its sensitivity command (docs/collect.md "AE
/// sensitivity").

#include <chrono>
#include <optional>
#include <string>

#include "aecal/core/devices.hpp"

namespace aecal {

class ForwardingAe : public AeSensor {
 public:
  /// `ae` must outlive this object.
  explicit ForwardingAe(AeSensor& ae) : ae_(ae) {}

  AeReading read(std::chrono::milliseconds timeout) override { return ae_.read(timeout); }
  /// The wrapped board's name (messages name the real device).
  std::string name() const override { return ae_.name(); }
  bool supportsSensitivity() const override { return ae_.supportsSensitivity(); }
  SensitivityRange sensitivityRange() const override { return ae_.sensitivityRange(); }
  void setSensitivity(double level) override { ae_.setSensitivity(level); }
  std::optional<double> sensitivity() const override { return ae_.sensitivity(); }

 protected:
  AeSensor& ae_;  ///< the wrapped board
};

}  // namespace aecal
