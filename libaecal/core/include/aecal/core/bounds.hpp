#pragma once
/// \file
/// The ranges every value read from a file must lie in, in one place: the readers (data sets
/// in CSV and JSON, results, journals) refuse a value outside them at its file, line and field,
/// and the localisation (aecal/core/localisation.hpp) refuses the same AE readings. The bounds
/// and why they are what they are: docs/formats.md "Bounds".
///
/// Each xxxProblem() returns "" for a value in range, else what is wrong with it in words
/// (the caller adds where it is).

#include <cmath>
#include <cstdio>
#include <string>

namespace aecal::bounds {

/// AE reading: ntotal, the line triggers the board counts per frame (usually the element
/// count) is in [1, kMaxNtotal]; ES (1-based element) in [1, ntotal]; TC >= 0 (a count).
inline constexpr int kMaxNtotal = 65536;
/// AE reading: DLY (receiver samples) in [0, kMaxDelaySamples]: 10^7 samples at 40 MHz are
/// 0.25 s, 385 m of water, far beyond any imaging depth.
inline constexpr double kMaxDelaySamples = 1e7;
/// Any time [s] (observation time, reading time), |t| <= kMaxTimeS: 10^10 s (317 years) holds
/// Unix time, and a time one can subtract from another without losing the millisecond.
inline constexpr double kMaxTimeS = 1e10;
/// Any length [mm] (positions, translations, p, TC-profile y), |v| <= kMaxLengthMm: 1 km, far
/// beyond any robot's reach, so that squares and sums of lengths stay finite.
inline constexpr double kMaxLengthMm = 1e6;
/// Probe geometry: element count in [1, kMaxNtotal], aperture in (0, 1000] mm, depth in
/// (0, 10^4] mm, sampling rate in (0, 10^10] Hz, speed of sound in (0, 10^5] m/s.
inline constexpr double kMaxApertureMm = 1000;
inline constexpr double kMaxDepthMm = 1e4;
inline constexpr double kMaxSamplingRateHz = 1e10;
inline constexpr double kMaxSosMPerS = 1e5;
/// A covariance entry [mm^2, rad^2 or mm rad], |v| <= kMaxLengthMm^2: a 1-sigma of 1 km, so
/// products with a Jacobian (corner uncertainty) stay finite.
inline constexpr double kMaxCovariance = kMaxLengthMm * kMaxLengthMm;
/// Image scale (mm per pixel or per mm) in (0, kMaxScale].
inline constexpr double kMaxScale = 1e3;

namespace detail {
inline std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
inline std::string range(double lo, double hi, bool lo_open) {
  return std::string(lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + "]";
}
/// "" when lo (<, or <= when !lo_open) v <= hi and v is finite.
inline std::string inRange(const char* name, double v, double lo, double hi, bool lo_open,
                           const char* why) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  if (ok) return {};
  return std::string(name) + " = " + num(v) + " is outside " + range(lo, hi, lo_open) + " (" +
         (lo_open && lo == 0 ? "a positive number: " : "") + why + ", docs/formats.md \"Bounds\")";
}
}  // namespace detail

inline std::string ntotalProblem(int ntotal) {
  return detail::inRange("ntotal", ntotal, 1, kMaxNtotal, false,
                         "line triggers per frame, usually the element count");
}
inline std::string esProblem(int es, int ntotal) {
  if (es >= 1 && es <= ntotal) return {};
  return "ES = " + std::to_string(es) + " is outside [1, ntotal = " + std::to_string(ntotal) +
         "] (ES is the 1-based element with the shortest delay, docs/formats.md \"Bounds\")";
}
inline std::string tcProblem(int tc) {
  if (tc >= 0) return {};
  return "TC = " + std::to_string(tc) +
         " is negative (a count of samples above threshold, docs/formats.md \"Bounds\")";
}
inline std::string delayProblem(double dly_samples) {
  return detail::inRange("DLY", dly_samples, 0, kMaxDelaySamples, false,
                         "one-way time of flight in receiver samples");
}
inline std::string timeProblem(double t_s) {
  return detail::inRange("time", t_s, -kMaxTimeS, kMaxTimeS, false, "seconds");
}
inline std::string lengthProblem(double mm) {
  return detail::inRange("length", mm, -kMaxLengthMm, kMaxLengthMm, false, "millimetres");
}
inline std::string elementCountProblem(int n) {
  return detail::inRange("element_count", n, 1, kMaxNtotal, false, "elements in the array");
}
inline std::string apertureProblem(double mm) {
  return detail::inRange("aperture_mm", mm, 0, kMaxApertureMm, true, "array length in mm");
}
inline std::string depthProblem(double mm) {
  return detail::inRange("depth_mm", mm, 0, kMaxDepthMm, true, "imaging depth in mm");
}
inline std::string samplingRateProblem(double hz) {
  return detail::inRange("sampling_rate_hz", hz, 0, kMaxSamplingRateHz, true,
                         "receiver sampling rate in Hz");
}
inline std::string sosProblem(double m_per_s) {
  return detail::inRange("sos_m_per_s", m_per_s, 0, kMaxSosMPerS, true, "speed of sound in m/s");
}
inline std::string covarianceProblem(double v) {
  return detail::inRange("covariance entry", v, -kMaxCovariance, kMaxCovariance, false,
                         "a 1-sigma of at most 1 km");
}
inline std::string scaleProblem(double s) {
  return detail::inRange("scale", s, 0, kMaxScale, true, "mm per unit of p");
}

}  // namespace aecal::bounds
