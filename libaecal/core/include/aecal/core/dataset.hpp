#pragma once
/// \file
/// The data model: an Observation is one static pose with the AE seen in the image; a Dataset
/// is a list of them with the metadata needed to interpret the numbers. Files are aecal::io's.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aecal/core/probe.hpp"

namespace aecal {

/// Unit of the image point p.
enum class PointUnit {
  Millimetre,  ///< p in mm in the image frame (the library's unit)
  Pixel,       ///< p in pixels along x (lateral) and z (axial); solve with scale to get spacing
};

/// One sample of a mid-plane search: where the probe was along image y and what TC was.
struct TcSample {
  /// Image-y offset of the probe from the observation's recorded pose [mm] (aecal collect
  /// writes it so; docs/formats.md).
  double y_mm = 0;
  int tc = 0;  ///< counts above threshold
};

/// One static observation: the tooltip pose and where the AE appears in the image.
struct Observation {
  /// Tooltip pose in the robot base (B in B X p = P) [mm]. A collection records the pose on
  /// the fitted TC peak: the robot's report moved along image y by at most 0.3 mm
  /// (docs/collect.md "Search while moving").
  Eigen::Isometry3d base_T_tool = Eigen::Isometry3d::Identity();
  /// AE in the image frame, (x, 0, z); y is elevational and 0 for an in-plane point.
  /// Unit given by Dataset::unit.
  Eigen::Vector3d p_image = Eigen::Vector3d::Zero();
  /// The raw AE board reading it was localised from, if any.
  std::optional<AeReading> reading;
  /// The AE board's sensitivity setting when `reading` was taken, in the board's own units,
  /// if the board has a sensitivity command (AeSensor, core/devices.hpp; docs/collect.md).
  std::optional<double> ae_sensitivity;
  /// Time the observation was recorded [s] (on the collecting Clock; 0 if unknown).
  double time_s = 0;
  /// Free-form labels ("eval", "rot_x+30", ...). No commas or newlines.
  std::vector<std::string> tags;
  /// The TC profile of the mid-plane search that preceded it, if recorded.
  std::vector<TcSample> tc_profile;
  /// Pose of the tracked marker on the probe in the tracker's frame (marker -> tracker) [mm],
  /// averaged while the arm was still, when a tracker was recorded (aecal collect --tracker;
  /// docs/collect.md "Tracked marker"). `aecal solve --pose tracker` uses it as B.
  std::optional<Eigen::Isometry3d> tracker_T_marker;
  /// The tooltip pose as the robot reported it for the recorded frame, before any move onto
  /// the fitted peak [mm], when the collection recorded it (no data lost: base_T_tool is
  /// derived from it). Not used by the solvers.
  std::optional<Eigen::Isometry3d> reported_base_T_tool = std::nullopt;
};

/// Ground truth, known only in simulation (or from an independent measurement).
struct GroundTruth {
  Eigen::Isometry3d tool_T_image = Eigen::Isometry3d::Identity();  ///< true X
  Eigen::Vector3d P_base = Eigen::Vector3d::Zero();                ///< true AE position [mm]
  double sos_true_m_per_s = 0;  ///< speed of sound of the simulated water [m/s]
  /// The true X in the tracked marker's frame (image -> marker) and the true AE in the
  /// tracker's frame [mm], when the data carry tracker poses (withPoses, core/pose_source.hpp).
  std::optional<Eigen::Isometry3d> marker_T_image = std::nullopt;
  std::optional<Eigen::Vector3d> P_tracker = std::nullopt;
};

/// A data set and what is needed to interpret it.
struct Dataset {
  PointUnit unit = PointUnit::Millimetre;
  ProbeGeometry probe;     ///< geometry and the SOS used to localise the AE
  std::string provenance;  ///< who/what made it: "aecal simulate --seed 7", "bench 2026-03-02"
  std::optional<GroundTruth> truth;
  std::vector<Observation> observations;
  /// What the reader repaired, one sentence each (docs/formats.md "Recorded rotations"); a
  /// solve carries them into CalibrationResult::warnings.
  std::vector<std::string> warnings;
};

}  // namespace aecal
