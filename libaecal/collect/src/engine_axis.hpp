#pragma once
// Private to the collection engine (engine.cpp): the search axis the strategies move along
// (search.hpp): Eq. 5 along image y from the search start, positions measured from the
// reported poses, and the sweep that reads the AE while the arm moves (docs/collect.md).

#include <functional>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/collect/search.hpp"
#include "engine_devices.hpp"

namespace aecal::collect::detail {

class EngineAxis final : public SearchAxis {
 public:
  /// From `start_cmd` (the commanded search start, the probe there now) with `X` (the planning
  /// X) and the AE expected at (0, gap, depth) in the start image. `on_tc` is told each TC read.
  EngineAxis(EngineDevices& devices, const CollectOptions& options,
             const Eigen::Isometry3d& start_cmd, const Eigen::Isometry3d& X, double gap_mm,
             double depth_mm, std::function<void(double)> on_tc);

  double moveTo(double s_mm) override;
  double readTc(int reads) override;
  bool canSweep() const override;
  /// One move along y at `speed`, an AE frame after another; each frame's position is the
  /// progress measured from the robot's pose at the frame's stamp less the AE latency
  /// (Robot::poseAt, CollectOptions::ae_latency_s: the UR adapter) or, from a robot without a
  /// stamped stream, the poses reported right after it (the simulator reports the pose at the
  /// frame's time; docs/simulator.md "Timing").
  std::vector<AxisSample> sweep(
      double s_to_mm, double speed_mm_per_s,
      const std::function<bool(const std::vector<AxisSample>&)>& keep_going) override;
  /// The board's frame period measured over the collection's sweeps (EngineDevices).
  double framePeriodS() const override;

  /// Readings taken at the current position since the last move.
  const std::vector<AeReading>& readingsHere() const { return readings_; }
  /// A sweep's frame and the (averaged) pose reported with it.
  struct Frame {
    AeReading reading;
    Eigen::Isometry3d pose;
  };
  const Frame& frame(int id) const { return frames_.at(static_cast<std::size_t>(id)); }

 private:
  /// Where the AE (assumed at q in the start image) is along y, seen from `now`.
  double progress(const Eigen::Isometry3d& now) const;

  EngineDevices& dev_;
  const CollectOptions& opt_;
  Eigen::Isometry3d start_cmd_, start_rep_, X_;
  Eigen::Vector3d q_image_;
  std::function<void(double)> on_tc_;
  std::vector<AeReading> readings_;
  std::vector<Frame> frames_;
};

}  // namespace aecal::collect::detail
