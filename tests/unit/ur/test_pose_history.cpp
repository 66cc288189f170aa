// PoseHistory (pose_history.hpp): the lower-envelope stamps of a pose stream and the pose at a
// time between two samples, on synthetic samples whose expected values are worked out by hand
// in the comments.

#include <catch2/catch.hpp>

#include <cmath>

#include "aecal/ur/pose_history.hpp"

using aecal::ur::PoseHistory;

namespace {

/// x = x_mm along base x, rotated by `angle` about base z.
Eigen::Isometry3d pose(double x_mm, double angle) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x_mm, 0.0, 0.0);
  return T;
}

double angleAboutZ(const Eigen::Isometry3d& T) {
  const Eigen::AngleAxisd a(T.linear());
  return a.angle() * a.axis().z();
}

}  // namespace

TEST_CASE("poseAt stamps: the smallest latency, not each sample's own receipt time") {
  // A 500 Hz stream (controller times 10.000, 10.002, 10.004, 10.006 s) received with
  // latencies of 5, 8, 8 and 5 ms: receipts 100.005, 100.010, 100.012, 100.011 s.
  PoseHistory h;
  h.add(100.005, 10.000, pose(0.0, 0.0));
  h.add(100.010, 10.002, pose(10.0, 0.1));
  h.add(100.012, 10.004, pose(20.0, 0.2));
  h.add(100.011, 10.006, pose(30.0, 0.3));
  // Lower hull of (c - 10, r - 100.005) = (0, 0), (2, 5), (4, 7), (6, 6) ms: (2, 5) and (4, 7)
  // lie above the segment from (0, 0) to (6, 6), so the hull is that one edge, slope 1: every
  // sample is stamped 5 ms (the smallest latency) after its controller time. The mean
  // controller time 10.003 s lies on it.
  const auto m = h.clockMap();
  REQUIRE(m.has_value());
  CHECK(m->rate == Approx(1.0).margin(1e-9));
  CHECK(m->offset_s == Approx(90.005).margin(1e-9));
  // The second sample arrived 3 ms late (100.010 s) but is stamped 100.007 s.
  CHECK(m->hostTimeOf(10.002) == Approx(100.007).margin(1e-9));
  CHECK(*h.oldestStampS() == Approx(100.005).margin(1e-9));
  CHECK(*h.newestStampS() == Approx(100.011).margin(1e-9));

  // 100.008 s is controller time 10.003 s, half-way between the second and third samples:
  // x = (10 + 20) / 2 = 15 mm, the rotation half-way, 0.15 rad about z. (Stamped by receipt,
  // 100.008 would be 3/5 of the way from 100.005 to 100.010: x = 6 mm.)
  const auto p = h.at(100.008);
  REQUIRE(p.has_value());
  CHECK(p->translation().x() == Approx(15.0).margin(1e-6));
  CHECK(p->translation().y() == Approx(0.0).margin(1e-12));
  CHECK(angleAboutZ(*p) == Approx(0.15).margin(1e-9));
  // A quarter of the way from the first to the second sample: 100.0055 s -> 2.5 mm, 0.025 rad.
  const auto q = h.at(100.0055);
  REQUIRE(q.has_value());
  CHECK(q->translation().x() == Approx(2.5).margin(1e-6));
  CHECK(angleAboutZ(*q) == Approx(0.025).margin(1e-9));
  // At a sample's stamp: that sample.
  CHECK(h.at(100.011)->translation().x() == Approx(30.0).margin(1e-6));
  // Outside the history: before the first stamp (100.005) or after the last (100.011).
  CHECK_FALSE(h.at(100.004).has_value());
  CHECK_FALSE(h.at(100.0115).has_value());
}

TEST_CASE("poseAt stamps follow a controller clock that runs at another rate") {
  // aecal-sim at 20x: controller time runs 20 times host time (c = 20 h). Samples at
  // c = 0, 0.04, 0.08, 0.12 s (h = 0, 2, 4, 6 ms) with latencies 1, 3, 1, 2 ms: receipts 1, 5,
  // 5, 8 ms.
  PoseHistory h;
  h.add(0.001, 0.00, pose(0.0, 0.0));
  h.add(0.005, 0.04, pose(4.0, 0.0));
  h.add(0.005, 0.08, pose(8.0, 0.0));
  h.add(0.008, 0.12, pose(12.0, 0.0));
  // Relative to the first: (0, 0), (0.04, 4), (0.08, 4), (0.12, 7) [s, ms]. (0.04, 4) lies above
  // the segment (0, 0)-(0.08, 4) (which is at 2 ms there): dropped. (0.08, 4) lies below the
  // segment (0, 0)-(0.12, 7) (4.67 ms there): kept. Hull (0, 0), (0.08, 4), (0.12, 7); the
  // mean controller time 0.06 s is on the first edge, slope 4 ms / 0.08 s = 0.05 = 1/20, so
  // h(c) = 1 ms + c / 20: the true host time plus the smallest latency.
  const auto m = h.clockMap();
  REQUIRE(m.has_value());
  CHECK(m->rate == Approx(0.05).margin(1e-12));
  CHECK(m->offset_s == Approx(0.001).margin(1e-12));
  // h = 4 ms is c = (4 - 1) / 0.05 ms = 0.06 s, half-way between the second and third
  // samples: x = 6 mm.
  const auto p = h.at(0.004);
  REQUIRE(p.has_value());
  CHECK(p->translation().x() == Approx(6.0).margin(1e-6));
}

TEST_CASE("pose history: a restarted controller clock starts it afresh, old samples drop out") {
  PoseHistory h(0.011);  // keep 11 ms
  for (int i = 0; i < 10; ++i) h.add(1.0 + 0.002 * i, 5.0 + 0.002 * i, pose(i, 0.0));
  // Receipts 1.000 ... 1.018 s: those within 11 ms of the newest (1.008 ... 1.018) remain.
  CHECK(h.size() == 6);
  CHECK(*h.oldestStampS() == Approx(1.008).margin(1e-9));
  // The controller rebooted: its time starts near 0 again. The history restarts from it.
  h.add(1.020, 0.5, pose(100.0, 0.0));
  CHECK(h.size() == 1);
  CHECK(h.at(1.020)->translation().x() == Approx(100.0).margin(1e-9));
  CHECK_FALSE(h.at(1.010).has_value());
  // Non-finite input is ignored.
  h.add(std::nan(""), 0.6, pose(1.0, 0.0));
  CHECK(h.size() == 1);
}

TEST_CASE("pose history: no pose across a gap in the stream") {
  PoseHistory h;
  h.add(1.000, 1.000, pose(0.0, 0.0));
  h.add(1.002, 1.002, pose(1.0, 0.0));
  h.add(1.302, 1.302, pose(2.0, 0.0));  // 300 ms without a package (more than kMaxGapS)
  // Rate 1 and offset 0 (every latency 0): 1.001 is between the first two samples, 2 ms apart.
  REQUIRE(h.at(1.001).has_value());
  CHECK(h.at(1.001)->translation().x() == Approx(0.5).margin(1e-6));
  CHECK_FALSE(h.at(1.100).has_value());
  CHECK(h.at(1.302)->translation().x() == Approx(2.0).margin(1e-9));  // on a sample: itself
}
