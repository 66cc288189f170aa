#pragma once
/// \file
/// The probe and the AE board's reading: plain data, shared by localisation, the simulator,
/// the serial adapter and the data model. Formulas live in localisation.hpp.

#include <array>
#include <optional>

#include <Eigen/Core>

namespace aecal {

/// One line from the AE board (paper, "AE US element").
struct AeReading {
  int ntotal = 0;          ///< line triggers per US frame (usually the element count)
  double dly_samples = 0;  ///< shortest one-way time of flight [receiver samples]
  int es = 0;              ///< 1-based element with the shortest DLY
  int tc = 0;              ///< counts above threshold; largest at the image mid-plane
  double t_s = 0;          ///< receipt time on the reader's Clock [s]
};

/// A linear probe and the AE receiver it is paired with.
struct ProbeGeometry {
  int element_count = 128;         ///< elements in the array
  double aperture_mm = 38.0;       ///< L_probe: array length [mm]; pitch = L / n
  double sampling_rate_hz = 40e6;  ///< f_s of the AE receiver [Hz]
  double sos_m_per_s = 1540.0;     ///< speed of sound assumed for localisation [m/s]
  double depth_mm = 40.0;          ///< imaging depth [mm]; used for the image corners

  double pitchMm() const { return aperture_mm / element_count; }

  /// The four image corners A, B, C, D (paper, Experiment III) in the image frame [mm]:
  /// (-L/2, 0, 0), (L/2, 0, 0), (-L/2, 0, depth), (L/2, 0, depth). With the defaults these
  /// are the paper's (+-19, 0, 0) and (+-19, 0, 40).
  std::array<Eigen::Vector3d, 4> corners() const {
    const double h = aperture_mm / 2.0;
    return {Eigen::Vector3d(-h, 0, 0), Eigen::Vector3d(h, 0, 0), Eigen::Vector3d(-h, 0, depth_mm),
            Eigen::Vector3d(h, 0, depth_mm)};
  }
};

}  // namespace aecal
