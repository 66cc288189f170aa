#pragma once
/// \file
/// Where the robot goes for a protocol target (paper Eq. 5-6, docs/math.md "Motion planning"), from
/// the current estimate of X and of the AE position P. The engine calls these with the
/// estimate it has at the time, so the plan improves as the online estimate does.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/core/motion.hpp"
#include "aecal/core/protocol.hpp"

namespace aecal::collect {

/// The estimate the planner works from.
struct PlanningFrame {
  Eigen::Isometry3d tool_T_image = Eigen::Isometry3d::Identity();  ///< X estimate
  Eigen::Vector3d P_base = Eigen::Vector3d::Zero();                ///< AE estimate [mm]
  /// Tooltip pose at the first mid-plane alignment (the protocol's reference orientation).
  Eigen::Isometry3d base_T_tool_origin = Eigen::Isometry3d::Identity();
};

/// The tooltip pose of a target: from the origin pose, rotate the image about the AE by
/// target.rotation_rad (Eq. 6), then translate it so that the AE appears at
/// (x, 0, z) = target.ae_xz_mm (Eq. 5 with t = p_curr - P_d). p_curr is where the estimate
/// puts the AE in the origin image: (B_origin X)^-1 P.
Eigen::Isometry3d planTargetPose(const PlanningFrame& frame, const ProtocolTarget& target);

/// The start of the mid-plane search for a goal: the image moved by (0, -gap, 0), so the AE
/// appears `gap_mm` ahead (+y) and the search moves towards +y (paper: adjust_gap = -5 mm).
Eigen::Isometry3d searchStartPose(const Eigen::Isometry3d& base_T_tool_goal,
                                  const Eigen::Isometry3d& tool_T_image, double gap_mm);

/// A protocol's first `fixed_targets` targets in protocol order, or with `reorder` greedily by
/// the smallest rotation from the last visited orientation (starting at the origin's; ties in
/// protocol order): the engine's visit order before issue 18 (CollectOptions::shortest_tour
/// off), and the order unreachableTargets() checks. Depends on the protocol only.
std::vector<std::size_t> protocolVisitOrder(const Protocol& protocol, std::size_t fixed_targets,
                                            bool reorder);

/// The targets `targets` (protocol indices) greedily by the nearest orientation: from target
/// `from`'s orientation (none: the origin's), always the smallest rotation next; ties in the
/// order of `targets`.
std::vector<std::size_t> nearestOrientationOrder(const Protocol& protocol,
                                                 const std::vector<std::size_t>& targets,
                                                 std::optional<std::size_t> from = std::nullopt);

/// A target no run can reach: in the visit order, the rotation from the orientation before it
/// (the origin's, or the previous target's that is not skipped) is larger than one move may
/// rotate, so its approach would be refused at every try.
struct UnreachableTarget {
  std::size_t index = 0;  ///< protocol index
  double step_rad = 0;    ///< the rotation its approach needs [rad]
  std::string from;       ///< "the origin" or "target N (label)"
};

/// The unreachable targets of `protocol` (all of them fixed) for a largest single rotation of
/// `max_move_rad` (SafetyLimits::max_move_rad), visiting as protocolVisitOrder(..., reorder)
/// and leaving out the protocol indices in `skipped`.
std::vector<UnreachableTarget> unreachableTargets(const Protocol& protocol, double max_move_rad,
                                                  bool reorder,
                                                  const std::vector<int>& skipped = {});

}  // namespace aecal::collect
