#pragma once
/// \file
/// The quality gate on the command line, one place for `solve` and `collect`: the bound
/// options and the verdict's wording (aecal/core/gate.hpp; docs/solvers.md "The quality gate").

#include <cstdio>
#include <string>

#include <fmt/core.h>
#include <CLI/CLI.hpp>

#include "aecal/core/gate.hpp"

namespace aecal::cli {

/// Adds --max-corner-sigma, --max-rotation-sigma, --max-scale-ratio and --max-noise-ratio,
/// bound to `c`.
inline void addGateOptions(CLI::App* sub, GateCriteria& c) {
  sub->add_option("--max-corner-sigma", c.max_corner_sigma_mm,
                  "Quality gate: largest predicted image-corner 1-sigma [mm] of a usable X\n"
                  "(the paper's best automatic repeatability; exit 5 above it)")
      ->check(CLI::Range(1e-6, 1e6))
      ->capture_default_str();
  sub->add_option("--max-rotation-sigma", c.max_rotation_sigma_deg,
                  "Quality gate: largest rotation 1-sigma of X [deg] (guards points beyond the image)")
      ->check(CLI::Range(1e-6, 180.0))
      ->capture_default_str();
  sub->add_option("--max-scale-ratio", c.max_scale_ratio,
                  "Quality gate: largest ratio of the estimated lateral and axial scales")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  sub->add_option("--max-noise-ratio", c.max_noise_ratio,
                  "Quality gate: largest ratio of the noise the residuals show to --sigma's")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
}

/// The verdict's first line, e.g. "verdict: Usable: worst corner sigma 0.21 mm (bound 0.80), ...".
inline void printGateVerdict(std::FILE* out, const GateVerdict& v) {
  fmt::print(out, "verdict: {}\n", v.headline);
  if (v.level != GateLevel::NotUsable) return;  // an amber headline already lists every reason
  for (std::size_t i = 1; i < v.reasons.size(); ++i) fmt::print(out, "  also: {}\n", v.reasons[i]);
}

/// After the result is written: exit 5 when the gate says not usable (the caller has already
/// left with 3 or 4 when the data are unobservable or the solver did not converge).
inline void exitIfNotUsable(std::FILE* out, const GateVerdict& v, const std::string& written) {
  if (v.usable()) return;
  fmt::print(out,
             "not usable: {}{}; `aecal export` refuses it (--force to export anyway). Exit 5.\n",
             v.reasons.empty() ? v.headline : v.reasons.front(),
             written.empty() ? "" : "; the result is written to " + written + ", marked not usable");
  throw Exit{kTooUncertain};
}

}  // namespace aecal::cli
