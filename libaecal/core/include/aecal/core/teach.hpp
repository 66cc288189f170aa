#pragma once
/// \file
/// What the user taught (paper, "Robot motion's definition"): plain data, shared by the
/// collection engine (which plans from it, collect::estimateFromTeach), the teach file
/// (aecal::io, written by `aecal teach`), the journal header and the simulator (whose simulated
/// user teaches one, sim::World::teach()).
///
/// Frames: base = robot base, tool = the TCP, image = the US image (origin at the probe face
/// centre, x lateral, y elevational, z axial). Poses are tooltip poses base_T_tool [mm].

#include <Eigen/Geometry>

namespace aecal {

/// The taught poses O, Px, Py, the measured probe offset and the tank's "up".
struct Teach {
  /// O: tooltip pose with the AE in front of the probe (a few mm ahead along image +y) [mm].
  Eigen::Isometry3d base_T_tool_O = Eigen::Isometry3d::Identity();
  /// Tooltip position after moving from O along the image's lateral axis x [mm].
  Eigen::Vector3d base_t_Px = Eigen::Vector3d::Zero();
  /// Tooltip position after moving from O along the image's elevational axis y [mm].
  Eigen::Vector3d base_t_Py = Eigen::Vector3d::Zero();
  /// Measured image origin (probe face centre) in the tool frame [mm] (ruler / CAD).
  Eigen::Vector3d tool_t_image_offset = Eigen::Vector3d::Zero();
  /// "Up" out of the tank in the base frame (unit vector): safe approaches retreat along it.
  Eigen::Vector3d base_up = Eigen::Vector3d::UnitZ();
};

}  // namespace aecal
