#include "aecal/sim/simulate.hpp"

#include <cmath>

#include <fmt/format.h>

#include "aecal/core/error.hpp"
#include "aecal/core/localisation.hpp"

namespace aecal::sim {

namespace {

Eigen::Matrix3d rotationFromVector(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

}  // namespace

void SimulateOptions::validate() const {
  auto fail = [](const char* field, double value, const char* what) {
    throw InvalidArgument(fmt::format("simulate options: {} = {} is out of range: it must be {}",
                                      field, value, what));
  };
  if (!(midplane_residual_mm >= 0.0)) fail("midplane_residual_mm", midplane_residual_mm, ">= 0");
  if (!(placement_error_mm >= 0.0)) fail("placement_error_mm", placement_error_mm, ">= 0");
  if (readings_per_observation < 1) {
    fail("readings_per_observation", readings_per_observation, ">= 1");
  }
  if (move_timeout.count() <= 0) {
    fail("move_timeout_ms", static_cast<double>(move_timeout.count()), "> 0");
  }
  if (read_timeout.count() <= 0) {
    fail("read_timeout_ms", static_cast<double>(read_timeout.count()), "> 0");
  }
}

Dataset simulateDataset(World& world, const Protocol& protocol, const SimulateOptions& options,
                        SimulateReport* report) {
  options.validate();
  const SimConfig& cfg = world.config();
  std::mt19937_64& rng = world.rng();
  std::normal_distribution<double> n01(0.0, 1.0);
  const double t_start = world.nowS();

  // The aligned origin: the taught O with the AE brought onto the mid-plane (y = 0), which is
  // where the paper's first mid-plane search ends.
  const Eigen::Isometry3d base_T_image_O = world.taught().base_T_tool_O * world.trueToolTImage();
  const Eigen::Matrix3d base_R_image0 = base_T_image_O.linear();

  Dataset data;
  data.unit = PointUnit::Millimetre;
  data.probe = cfg.probe;
  data.provenance =
      fmt::format("aecal::sim::simulateDataset protocol '{}' seed {}", protocol.name, cfg.seed);
  data.truth = world.groundTruth();

  SimRobot& robot = world.robot();
  SimAeSensor& ae = world.ae();
  for (const ProtocolTarget& target : protocol.targets) {
    const double ex = options.placement_error_mm * n01(rng);
    const double ey = options.midplane_residual_mm * n01(rng);
    const double ez = options.placement_error_mm * n01(rng);
    const Eigen::Vector3d p_desired(target.ae_xz_mm.x() + ex, ey, target.ae_xz_mm.y() + ez);
    // Eq. 6 about the AE, then Eq. 5 to place it: the new image orientation is R0 exp(theta^)
    // and the AE (fixed at P) appears at p_desired.
    const Eigen::Matrix3d base_R_image = base_R_image0 * rotationFromVector(target.rotation_rad);
    const Eigen::Isometry3d base_T_tool = world.toolPoseSeeing(p_desired, base_R_image);
    robot.moveTo(base_T_tool, robot.defaultLimits(), options.move_timeout);

    // Readings whose fields are out of range (a garbled line) are discarded and read again, as
    // a collection would; a garbled line that happens to look valid is kept: an outlier.
    AeReading best;
    int valid = 0;
    for (int attempt = 0; valid < options.readings_per_observation; ++attempt) {
      if (attempt >= 10 * options.readings_per_observation) {
        throw IoError(fmt::format(
            "sim AE: {} readings in a row out of range at target '{}'; the line is garbled",
            attempt, target.label));
      }
      const AeReading r = ae.read(options.read_timeout);
      if (r.ntotal <= 0 || r.es < 1 || r.es > r.ntotal || r.dly_samples < 0) continue;
      if (valid == 0 || r.tc > best.tc) best = r;
      ++valid;
    }
    if (best.tc <= 0) {
      if (report) {
        const ReadingTruth truth = world.truthAt(robot.truePose());
        report->skipped.push_back(
            fmt::format("{}: TC = 0 (beam at {:.1f} deg to the AE axis, cut-off {:.1f} deg; "
                        "expected TC {:.1f})",
                        target.label, truth.beam_angle_rad * 180.0 / M_PI,
                        cfg.ae.directivity_cutoff_deg, truth.tc_expected));
      }
      continue;
    }
    Observation ob;
    ob.base_T_tool = robot.pose();
    ob.reading = best;
    ob.p_image = localise(best, cfg.probe);
    ob.time_s = best.t_s;
    if (!target.label.empty()) ob.tags.push_back(target.label);
    data.observations.push_back(std::move(ob));
  }
  if (report) report->simulated_time_s = world.nowS() - t_start;
  return data;
}

}  // namespace aecal::sim
