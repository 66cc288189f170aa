// The visit order (collect/tour.hpp, docs/collect.md "Visit order").
#include "aecal/collect/tour.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "aecal/collect/safety.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/motion.hpp"
#include "engine_approach.hpp"

namespace aecal::collect {

double plannedMotionS(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to,
                      const MoveLimits& limits, double angular_accel_rad_per_s2) {
  const double d = (to.translation() - from.translation()).norm();
  const double angle = Eigen::AngleAxisd(from.linear().transpose() * to.linear()).angle();
  return std::max(
      trapezoidDurationS(d, limits.speed_mm_per_s, limits.accel_mm_per_s2),
      trapezoidDurationS(angle, limits.angular_speed_rad_per_s, angular_accel_rad_per_s2));
}

double tourTimeS(const TourCosts& cost, std::size_t start, const std::vector<std::size_t>& order) {
  double t = 0;
  std::size_t at = start;
  for (const std::size_t k : order) {
    t += cost.at(at).at(k);
    at = k;
  }
  return t;
}

namespace {

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
constexpr double kEps = 1e-9;

/// Local search on one open path (2-opt and Or-opt, first improvement, scanned in a fixed
/// order: deterministic).
class PathImprover {
 public:
  PathImprover(const TourCosts& cost, std::size_t start) : c_(cost), s_(start) {}

  void improve(std::vector<std::size_t>& p) const {
    // Each applied move shortens the path by more than kEps, so this ends; the cap is a guard.
    for (int pass = 0; pass < 10000; ++pass)
      if (!twoOpt(p) && !orOpt(p)) return;
  }

 private:
  /// Cost of a -> b; nothing after the path's end costs nothing.
  double c(std::size_t a, std::size_t b) const { return b == kNone ? 0.0 : c_[a][b]; }

  /// Reverse p[i..j] when that shortens the path (the legs inside change direction: the costs
  /// are not symmetric, so their sums forward and backward are kept as prefix sums).
  bool twoOpt(std::vector<std::size_t>& p) const {
    const std::size_t n = p.size();
    if (n < 2) return false;
    std::vector<double> fwd(n, 0.0), bwd(n, 0.0);
    for (std::size_t k = 1; k < n; ++k) {
      fwd[k] = fwd[k - 1] + c_[p[k - 1]][p[k]];
      bwd[k] = bwd[k - 1] + c_[p[k]][p[k - 1]];
    }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const std::size_t prev = i == 0 ? s_ : p[i - 1];
      for (std::size_t j = i + 1; j < n; ++j) {
        const std::size_t next = j + 1 < n ? p[j + 1] : kNone;
        const double delta = c(prev, p[j]) + c(p[i], next) - c(prev, p[i]) - c(p[j], next) +
                             (bwd[j] - bwd[i]) - (fwd[j] - fwd[i]);
        if (delta < -kEps) {
          std::reverse(p.begin() + static_cast<std::ptrdiff_t>(i),
                       p.begin() + static_cast<std::ptrdiff_t>(j) + 1);
          return true;
        }
      }
    }
    return false;
  }

  /// Move p[i..i+L-1] (L = 1..3), as it is or reversed, to another place when that shortens the
  /// path.
  bool orOpt(std::vector<std::size_t>& p) const {
    const std::size_t n = p.size();
    for (std::size_t L = 1; L <= 3 && L < n; ++L) {
      for (std::size_t i = 0; i + L <= n; ++i) {
        const std::size_t first = p[i], last = p[i + L - 1];
        const std::size_t prev = i == 0 ? s_ : p[i - 1];
        const std::size_t next = i + L < n ? p[i + L] : kNone;
        const double removed = c(prev, next) - c(prev, first) - c(last, next);
        double inner_fwd = 0, inner_bwd = 0;
        for (std::size_t k = i; k + 1 < i + L; ++k) {
          inner_fwd += c_[p[k]][p[k + 1]];
          inner_bwd += c_[p[k + 1]][p[k]];
        }
        // The path without the stretch: r[t] = p[t] below i, p[t + L] from i on. Insert before
        // r[t] (t = n - L: at the end); t = i puts it back where it was.
        const std::size_t m = n - L;
        auto r = [&](std::size_t t) { return t < i ? p[t] : p[t + L]; };
        for (std::size_t t = 0; t <= m; ++t) {
          if (t == i) continue;
          const std::size_t a = t == 0 ? s_ : r(t - 1);
          const std::size_t b = t < m ? r(t) : kNone;
          for (const bool reversed : {false, true}) {
            if (reversed && L == 1) continue;
            const std::size_t x = reversed ? last : first, y = reversed ? first : last;
            const double delta =
                removed + c(a, x) + c(y, b) - c(a, b) + (reversed ? inner_bwd - inner_fwd : 0.0);
            if (delta < -kEps) {
              std::vector<std::size_t> seg(p.begin() + static_cast<std::ptrdiff_t>(i),
                                           p.begin() + static_cast<std::ptrdiff_t>(i + L));
              if (reversed) std::reverse(seg.begin(), seg.end());
              std::vector<std::size_t> q;
              q.reserve(n);
              for (std::size_t u = 0; u < t; ++u) q.push_back(r(u));
              q.insert(q.end(), seg.begin(), seg.end());
              for (std::size_t u = t; u < m; ++u) q.push_back(r(u));
              p = std::move(q);
              return true;
            }
          }
        }
      }
    }
    return false;
  }

  const TourCosts& c_;
  std::size_t s_;
};

}  // namespace

std::vector<std::size_t> shortestTour(const TourCosts& cost, std::size_t start,
                                      const std::vector<std::size_t>& nodes,
                                      const std::vector<std::vector<std::size_t>>& initial) {
  const std::size_t N = cost.size();
  for (const auto& row : cost)
    if (row.size() != N)
      throw InvalidArgument(fmt::format(
          "shortestTour: the cost matrix must be square ({} rows, a row of {})", N, row.size()));
  if (start >= N)
    throw InvalidArgument(fmt::format("shortestTour: start node {} is not below {}", start, N));
  std::vector<bool> wanted(N, false);
  for (const std::size_t k : nodes) {
    if (k >= N || k == start || wanted[k])
      throw InvalidArgument(fmt::format(
          "shortestTour: node {} is outside the {} nodes, the start, or listed twice", k, N));
    wanted[k] = true;
  }
  std::vector<std::vector<std::size_t>> candidates;
  for (const auto& order : initial) {
    std::vector<std::size_t> a = order, b = nodes;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b)
      throw InvalidArgument("shortestTour: an initial order is not a permutation of the nodes");
    candidates.push_back(order);
  }
  // Nearest neighbour in planned time (ties: the lower node).
  {
    std::vector<std::size_t> order;
    std::vector<bool> left = wanted;
    std::size_t at = start;
    for (std::size_t step = 0; step < nodes.size(); ++step) {
      std::size_t best = kNone;
      for (std::size_t k = 0; k < N; ++k)
        if (left[k] && (best == kNone || cost[at][k] < cost[at][best] - kEps)) best = k;
      left[best] = false;
      order.push_back(best);
      at = best;
    }
    candidates.push_back(std::move(order));
  }
  const PathImprover improver(cost, start);
  std::vector<std::size_t> best;
  double best_t = std::numeric_limits<double>::infinity();
  for (auto& order : candidates) {
    improver.improve(order);
    const double t = tourTimeS(cost, start, order);
    if (t < best_t - kEps) {
      best_t = t;
      best = order;
    }
  }
  return best;
}

VisitPlanner::VisitPlanner(const PlanningFrame& frame, const Protocol& protocol,
                           std::size_t targets, const CollectOptions& options,
                           const Eigen::Vector3d& base_up, bool blended)
    : n_(std::min(targets, protocol.targets.size())),
      protocol_(protocol),
      frame_(frame),
      opt_(options),
      base_up_(base_up) {
  after_.assign(n_ + 1, frame.base_T_tool_origin);
  start_.assign(n_, frame.base_T_tool_origin);
  planned_.assign(n_ + 1, true);
  for (std::size_t k = 0; k < n_; ++k) {
    try {
      after_[k] = planTargetPose(frame_, protocol_.targets[k]);
      start_[k] = searchStartPose(after_[k], frame_.tool_T_image, opt_.adjust_gap_mm);
    } catch (const InvalidArgument&) {
      planned_[k] = false;  // a non-finite plan: every leg to or from it is refused
    }
  }
  const double per_move = opt_.plan_program_start_s + (blended ? 0.0 : opt_.plan_settle_s);
  cost_.assign(n_ + 1, std::vector<double>(n_ + 1, 0.0));
  for (std::size_t a = 0; a <= n_; ++a) {
    for (std::size_t b = 0; b < n_; ++b) {
      if (a == b) continue;
      if (!planned_[a] || !planned_[b]) {
        cost_[a][b] = kRefusedS;
        continue;
      }
      double t = 0;
      Eigen::Isometry3d from = after_[a];
      for (const Eigen::Isometry3d& to : approachMoves(a, b)) {
        t += per_move + plannedMotionS(from, to, opt_.move, opt_.plan_angular_accel_rad_per_s2);
        try {
          checkMove(from, to, opt_.move, opt_.safety);
        } catch (const MoveRefused&) {
          t += kRefusedS;
        }
        from = to;
      }
      cost_[a][b] = t;
    }
  }
}

std::vector<Eigen::Isometry3d> VisitPlanner::approachMoves(std::size_t from, std::size_t to) const {
  if (from > n_ || to >= n_)
    throw InvalidArgument(
        fmt::format("VisitPlanner: no leg from node {} to node {} ({} targets)", from, to, n_));
  const detail::ApproachPlanner planner(frame_, opt_, base_up_, origin_known_);
  return planner.moves(after_[from], start_[to]);
}

std::vector<std::size_t> VisitPlanner::nearestOrientation(
    std::size_t start, const std::vector<std::size_t>& nodes) const {
  std::vector<std::size_t> sorted = nodes;
  std::sort(sorted.begin(), sorted.end());
  return nearestOrientationOrder(protocol_, sorted,
                                 start == n_ ? std::nullopt : std::optional<std::size_t>(start));
}

std::vector<std::size_t> VisitPlanner::tour(std::size_t start,
                                            const std::vector<std::size_t>& nodes) const {
  return shortestTour(cost_, start, nodes, {nearestOrientation(start, nodes)});
}

}  // namespace aecal::collect
