#pragma once
/// \file
/// The order a collection visits its targets in (docs/collect.md "Visit order"): the shortest
/// tour in planned time. Each leg costs what the engine's safe approach to the next search
/// start would take: its moves (one straight move when the clearance proof passes, else the
/// raise and descent, ApproachPlanner in the engine), each a program start, the motion (the
/// trapezoid of the translation and of the rotation, the longer) and the settle, unless the
/// approach is blended into a sweep. The order is a pure function of the plan's inputs (the
/// frame at the origin, the protocol, the targets left, where the tour starts), so a resumed
/// run visits what remains as the uninterrupted run would have.

#include <cstddef>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/planner.hpp"
#include "aecal/core/devices.hpp"
#include "aecal/core/protocol.hpp"

namespace aecal::collect {

/// Planned motion time of one straight move from `from` to `to` [s]: the trapezoid of the
/// translation (limits' speed and acceleration) and of the rotation (limits' angular speed,
/// `angular_accel_rad_per_s2`), the longer of the two, as the simulated arm moves
/// (docs/simulator.md; trapezoidDurationS in core/motion.hpp). Without program start or settle.
double plannedMotionS(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to,
                      const MoveLimits& limits, double angular_accel_rad_per_s2);

/// cost[a][b]: the planned time from node a to node b [s] (not symmetric).
using TourCosts = std::vector<std::vector<double>>;

/// Planned time of the open path `start` -> order[0] -> order[1] -> ... [s].
double tourTimeS(const TourCosts& cost, std::size_t start, const std::vector<std::size_t>& order);

/// The order of `nodes` (start excluded) for the open path from `start` with the least
/// tourTimeS, by local search: every order in `initial` (each a permutation of `nodes`) and
/// the nearest-neighbour order (ties: the lower node) are improved by 2-opt (reverse a stretch)
/// and Or-opt (move one to three consecutive nodes elsewhere, reversed or not) until no move
/// shortens the path by more than 1e-9 s; the shortest result is returned (ties: the first,
/// `initial` before the nearest-neighbour order). Never longer than any order in `initial`.
/// Deterministic. Throws InvalidArgument for a node outside the cost matrix or an `initial`
/// order that is not a permutation of `nodes`.
std::vector<std::size_t> shortestTour(const TourCosts& cost, std::size_t start,
                                      const std::vector<std::size_t>& nodes,
                                      const std::vector<std::vector<std::size_t>>& initial = {});

/// Plans the visit order of a protocol's first `targets` targets (nodes 0 .. targets - 1) and
/// the origin (node `targets`, the pose of `frame.base_T_tool_origin`), with the engine's safe
/// approach and `options` (move limits, clearance margins, safety limits, plan_* times).
/// A target node's pose after its search is its planned pose on the mid-plane
/// (planTargetPose); its approach goes to its search start from the paper's gap
/// (adjust_gap_mm, the farthest a search starts from).
class VisitPlanner {
 public:
  /// `blended`: the approaches are blended into the sweeps (no settle, docs/collect.md).
  VisitPlanner(const PlanningFrame& frame, const Protocol& protocol, std::size_t targets,
               const CollectOptions& options, const Eigen::Vector3d& base_up, bool blended);

  std::size_t originNode() const { return n_; }
  /// Planned time of the approach from node `from` to node `to` [s]: per move, the program start,
  /// the motion (plannedMotionS) and the settle unless blended; kRefusedS more for a move the
  /// safety limits refuse (workspace box, largest move).
  double legS(std::size_t from, std::size_t to) const { return cost_.at(from).at(to); }
  /// The moves the approach from `from` to `to` would send (the engine's safe approach).
  std::vector<Eigen::Isometry3d> approachMoves(std::size_t from, std::size_t to) const;
  /// Planned time of visiting `order` from `start` [s].
  double timeS(std::size_t start, const std::vector<std::size_t>& order) const {
    return tourTimeS(cost_, start, order);
  }
  /// The greedy order of before: always the nearest orientation next (from `start`'s, the
  /// origin's being the identity; ties in protocol order).
  std::vector<std::size_t> nearestOrientation(std::size_t start,
                                              const std::vector<std::size_t>& nodes) const;
  /// The shortest tour (shortestTour from the nearest-orientation order and the nearest
  /// neighbour in planned time).
  std::vector<std::size_t> tour(std::size_t start, const std::vector<std::size_t>& nodes) const;
  const TourCosts& costs() const { return cost_; }

  /// Added to a leg's time per refused move: larger than any tour of feasible legs [s].
  static constexpr double kRefusedS = 1e6;

 private:
  std::size_t n_;
  Protocol protocol_;
  std::vector<Eigen::Isometry3d> after_;  ///< per node: where the arm is after it
  std::vector<Eigen::Isometry3d> start_;  ///< per target node: its search start
  std::vector<bool> planned_;             ///< per node: its poses could be planned
  TourCosts cost_;
  PlanningFrame frame_;
  CollectOptions opt_;
  Eigen::Vector3d base_up_;
  bool origin_known_ = true;
};

}  // namespace aecal::collect
