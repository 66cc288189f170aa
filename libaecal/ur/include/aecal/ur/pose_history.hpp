#pragma once
/// \file
/// PoseHistory: the last seconds of a controller's pose stream, each sample stamped on the
/// host's clock, so a sensor reading stamped on that clock can be paired with where the arm was
/// when it was taken (UrRobot::poseAt; docs/hardware.md "Search while moving on a UR").
///
/// The stamp of a sample is not its receipt time: network and scheduling delays only ever make
/// a sample late, by a varying amount. Each sample carries the controller's own time (RTDE
/// `timestamp`), so the host time of controller time c is modelled as h(c) = offset + rate c,
/// the line under every (controller time, receipt time) point of the history that touches it
/// at the smallest delays: the lower envelope. Of the lines under all points, it is the one
/// closest to them in sum (Moon, Skelly and Towsley, "Estimation and removal of clock skew
/// from network delay measurements", IEEE INFOCOM 1999): the edge of the points' lower convex
/// hull above their mean controller time. `rate` is 1 on a real controller (a clock's drift of
/// 1e-4 moves it by 0.2 ms over the 2 s window, and the window follows it) and 1/time_scale
/// on a simulator running scaled time (aecal-sim --time-scale). What it cannot see: a delay
/// that every sample of the window shares (the smallest latency itself, ~0.1 ms on a direct
/// cable) is counted as the controller's clock being late.

#include <cstddef>
#include <deque>
#include <optional>

#include <Eigen/Geometry>

namespace aecal::ur {

/// host time = offset_s + rate * controller time.
struct ClockMap {
  double offset_s = 0.0;  ///< [s]
  double rate = 1.0;      ///< host seconds per controller second
  double hostTimeOf(double controller_s) const { return offset_s + rate * controller_s; }
  double controllerTimeOf(double host_s) const { return (host_s - offset_s) / rate; }
};

/// See file comment. Not thread-safe (UrRobot guards it).
class PoseHistory {
 public:
  /// Keeps the samples received within `span_s` of the newest [host s], at most `max_samples`.
  explicit PoseHistory(double span_s = 2.0, std::size_t max_samples = 32768);

  /// A sample received at host time `receipt_s` that the controller stamped `controller_s`
  /// (its RTDE `timestamp`; without one pass the receipt time). A controller time at or before
  /// the newest one (a rebooted controller, a repeated package) starts the history afresh.
  void add(double receipt_s, double controller_s, const Eigen::Isometry3d& pose);

  /// The lower envelope of the history (file comment); nullopt while empty. With one sample,
  /// rate 1 through it.
  std::optional<ClockMap> clockMap() const;
  /// The pose at host time `t_s`: translation linear and rotation slerp between the two samples
  /// whose stamps (clockMap()) bracket it; nullopt outside [oldest, newest] stamp, and between
  /// two samples more than kMaxGapS apart (a gap in the stream).
  std::optional<Eigen::Isometry3d> at(double t_s) const;
  /// The stamps (clockMap()) of the oldest and newest sample; nullopt while empty.
  std::optional<double> oldestStampS() const;
  std::optional<double> newestStampS() const;

  /// The longest stretch between two samples interpolated over [s]: 12 periods at 125 Hz (a
  /// controller short of time skips packages, the RTDE guide says; a reconnect is longer).
  static constexpr double kMaxGapS = 0.1;

  std::size_t size() const { return samples_.size(); }
  void clear() { samples_.clear(); }

 private:
  struct Sample {
    double controller_s;
    double receipt_s;
    Eigen::Quaterniond rotation;
    Eigen::Vector3d translation;
  };
  double span_s_;
  std::size_t max_samples_;
  std::deque<Sample> samples_;
};

}  // namespace aecal::ur
