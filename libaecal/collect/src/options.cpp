// The names of a run's Status and Phase, and CollectOptions' strategy presets (engine.hpp;
// docs/collect.md).
#include "aecal/collect/engine.hpp"

#include <fmt/format.h>

#include "aecal/core/error.hpp"

namespace aecal::collect {

const char* toString(Status s) {
  switch (s) {
    case Status::Completed:
      return "completed";
    case Status::NotFound:
      return "AE not found";
    case Status::ProtectiveStop:
      return "protective stop";
    case Status::ConnectionLost:
      return "robot connection lost";
    case Status::RobotTimeout:
      return "robot timeout";
    case Status::AeSilent:
      return "AE silent";
    case Status::MoveRefused:
      return "move refused";
    case Status::Interrupted:
      return "interrupted";
    case Status::ProbeMismatch:
      return "probe mismatch";
    case Status::TrackerLost:
      return "tracker lost";
    case Status::TrackerUnsteady:
      return "tracker unsteady";
  }
  return "unknown";
}

const char* toString(Phase p) {
  switch (p) {
    case Phase::Moving:
      return "moving";
    case Phase::Searching:
      return "searching";
    case Phase::Recording:
      return "recording";
    case Phase::Estimating:
      return "estimating";
  }
  return "unknown";
}

double defaultAeLatencyS(double line_s, double frame_period_s) {
  return 0.5 * frame_period_s + line_s;
}

void CollectOptions::applyStrategyPreset() {
  if (strategy == "paper") {
    adjust_gap_mm = 5.0;
    adaptive_gap = false;
    raise_only_when_rotating = false;
    straight_when_clear = false;
    min_raise_mm = 0.0;
    reorder_targets = false;
    blend_approach = false;
    search.paper_reads_per_sample = 1;
  } else if (strategy == "fast") {
    adaptive_gap = true;
    raise_only_when_rotating = true;
    straight_when_clear = true;
    reorder_targets = true;
    blend_approach = true;
  } else {
    throw InvalidArgument(
        fmt::format("unknown collection strategy '{}': use 'paper' or 'fast'", strategy));
  }
}

}  // namespace aecal::collect
