// The engine's search axis (engine_axis.hpp).
#include "engine_axis.hpp"

#include <algorithm>
#include <optional>
#include <utility>

#include "aecal/core/motion.hpp"

namespace aecal::collect::detail {

EngineAxis::EngineAxis(EngineDevices& devices, const CollectOptions& options,
                       const Eigen::Isometry3d& start_cmd, const Eigen::Isometry3d& X,
                       double gap_mm, double depth_mm, std::function<void(double)> on_tc)
    : dev_(devices),
      opt_(options),
      start_cmd_(start_cmd),
      start_rep_(devices.averagedPose()),
      X_(X),
      q_image_(0.0, gap_mm, depth_mm),
      on_tc_(std::move(on_tc)) {}

double EngineAxis::progress(const Eigen::Isometry3d& now) const {
  return q_image_.y() - ((now * X_).inverse() * (start_rep_ * X_ * q_image_)).y();
}

double EngineAxis::moveTo(double s_mm) {
  dev_.move(translateImage(start_cmd_, X_, Eigen::Vector3d(0.0, s_mm, 0.0)));
  readings_.clear();
  // Where the AE (assumed at q in the start image) now is: the measured progress along y,
  // averaged over a few reported poses (the controller streams them; each is noisy).
  double sum = 0;
  const int n = std::max(1, opt_.pose_samples);
  for (int k = 0; k < n; ++k) sum += progress(dev_.pose());
  return sum / n;
}

double EngineAxis::readTc(int reads) {
  double sum = 0;
  for (int k = 0; k < reads; ++k) {
    readings_.push_back(dev_.readValid());
    sum += readings_.back().tc;
  }
  const double tc = sum / reads;
  if (on_tc_) on_tc_(tc);
  return tc;
}

bool EngineAxis::canSweep() const { return dev_.robot().supportsStartMove(); }

std::vector<AxisSample> EngineAxis::sweep(
    double s_to_mm, double speed_mm_per_s,
    const std::function<bool(const std::vector<AxisSample>&)>& keep_going) {
  MoveLimits limits = opt_.move;
  limits.speed_mm_per_s = std::min(limits.speed_mm_per_s, speed_mm_per_s);
  dev_.startMove(translateImage(start_cmd_, X_, Eigen::Vector3d(0.0, s_to_mm, 0.0)), limits);
  readings_.clear();
  std::vector<AxisSample> out;
  double last_t = -1;
  for (;;) {
    const bool moving = dev_.moveInProgress();
    const AeReading r = dev_.readValid();
    // Where the arm was when the frame saw the AE, from a robot's stamped stream; else the
    // poses reported after the frame (docs/hardware.md "Search while moving on a UR").
    const double latency_s =
        opt_.ae_latency_s.value_or(defaultAeLatencyS(opt_.ae_line_s, framePeriodS()));
    const std::optional<Eigen::Isometry3d> stamped = dev_.poseAt(r.t_s - latency_s);
    const Eigen::Isometry3d p = stamped ? *stamped : dev_.averagedPose();
    if (last_t >= 0 && r.t_s > last_t) dev_.noteFramePeriod(r.t_s - last_t);
    last_t = r.t_s;
    frames_.push_back({r, p});
    out.push_back(AxisSample{progress(p), static_cast<double>(r.tc), 1,
                             static_cast<int>(frames_.size()) - 1});
    if (on_tc_) on_tc_(r.tc);
    if (!moving) break;
    if (!keep_going(out)) {
      dev_.stop();
      break;
    }
  }
  dev_.ensureReady();  // a protective stop or a lost connection ended the sweep
  return out;
}

double EngineAxis::framePeriodS() const { return dev_.framePeriodS(); }

}  // namespace aecal::collect::detail
