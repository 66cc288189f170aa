#include "aecal/ur/pose_history.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "aecal/core/error.hpp"

namespace aecal::ur {

PoseHistory::PoseHistory(double span_s, std::size_t max_samples)
    : span_s_(span_s), max_samples_(max_samples) {
  if (!(std::isfinite(span_s) && span_s > 0) || max_samples < 2)
    throw InvalidArgument("PoseHistory: span_s must be finite and > 0, max_samples >= 2");
}

void PoseHistory::add(double receipt_s, double controller_s, const Eigen::Isometry3d& pose) {
  if (!std::isfinite(receipt_s) || !std::isfinite(controller_s) || !pose.matrix().allFinite())
    return;
  if (!samples_.empty() && !(controller_s > samples_.back().controller_s)) samples_.clear();
  samples_.push_back(Sample{controller_s, receipt_s, Eigen::Quaterniond(pose.linear()).normalized(),
                            pose.translation()});
  while (samples_.size() > max_samples_ ||
         (samples_.size() > 1 && receipt_s - samples_.front().receipt_s > span_s_))
    samples_.pop_front();
}

std::optional<ClockMap> PoseHistory::clockMap() const {
  if (samples_.empty()) return std::nullopt;
  // Relative to the first sample, so the differences keep their digits (controller and host
  // times may be 1e5 s since boot).
  const double c0 = samples_.front().controller_s, r0 = samples_.front().receipt_s;
  if (samples_.size() == 1) return ClockMap{r0 - c0, 1.0};
  // Lower convex hull (Andrew's monotone chain; controller times strictly increase).
  struct P {
    double c, r;
  };
  std::vector<P> hull;
  hull.reserve(samples_.size());
  double c_sum = 0;
  for (const Sample& s : samples_) {
    const P p{s.controller_s - c0, s.receipt_s - r0};
    c_sum += p.c;
    while (hull.size() >= 2) {
      const P& o = hull[hull.size() - 2];
      const P& a = hull.back();
      // a is not below the segment o -> p: not a vertex of the lower hull.
      if ((a.c - o.c) * (p.r - o.r) - (a.r - o.r) * (p.c - o.c) <= 0)
        hull.pop_back();
      else
        break;
    }
    hull.push_back(p);
  }
  const double c_mean = c_sum / static_cast<double>(samples_.size());
  // The edge over the mean controller time: the highest line under every point at the mean.
  std::size_t k = 0;
  while (k + 2 < hull.size() && hull[k + 1].c <= c_mean) ++k;
  const P& a = hull[k];
  const P& b = hull[k + 1];
  const double rate = (b.r - a.r) / (b.c - a.c);
  // h(c) = r0 + a.r + rate (c - c0 - a.c)
  return ClockMap{r0 + a.r - rate * (c0 + a.c), rate};
}

std::optional<double> PoseHistory::oldestStampS() const {
  const auto m = clockMap();
  if (!m) return std::nullopt;
  return m->hostTimeOf(samples_.front().controller_s);
}

std::optional<double> PoseHistory::newestStampS() const {
  const auto m = clockMap();
  if (!m) return std::nullopt;
  return m->hostTimeOf(samples_.back().controller_s);
}

std::optional<Eigen::Isometry3d> PoseHistory::at(double t_s) const {
  const auto m = clockMap();
  if (!m || !std::isfinite(t_s) || !(m->rate > 0)) return std::nullopt;
  // A time at the first or last stamp maps back to that sample's controller time up to
  // rounding: 1 ns of slack.
  constexpr double kSlackS = 1e-9;
  double c = m->controllerTimeOf(t_s);
  if (c < samples_.front().controller_s - kSlackS || c > samples_.back().controller_s + kSlackS)
    return std::nullopt;
  c = std::clamp(c, samples_.front().controller_s, samples_.back().controller_s);
  // First sample with controller time >= c.
  const auto hi = std::lower_bound(samples_.begin(), samples_.end(), c,
                                   [](const Sample& s, double v) { return s.controller_s < v; });
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  if (hi->controller_s == c || hi == samples_.begin()) {
    out.linear() = hi->rotation.toRotationMatrix();
    out.translation() = hi->translation;
    return out;
  }
  const Sample& b = *hi;
  const Sample& a = *(hi - 1);
  // Across a gap in the stream (a reconnect, a stalled controller) the arm did not move in a
  // straight line at constant speed: no pose there.
  if (m->rate * (b.controller_s - a.controller_s) > kMaxGapS) return std::nullopt;
  const double u = (c - a.controller_s) / (b.controller_s - a.controller_s);
  out.linear() = a.rotation.slerp(u, b.rotation).toRotationMatrix();
  out.translation() = a.translation + u * (b.translation - a.translation);
  return out;
}

}  // namespace aecal::ur
