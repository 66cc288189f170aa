// Whole-file I/O, number formatting and the validation shared by both data-set formats.
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <Eigen/SVD>
#include <fmt/format.h>

#include "aecal/core/bounds.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/input_file.hpp"
#include "aecal/core/tag.hpp"
#include "aecal/io/output.hpp"
#include "detail.hpp"

namespace aecal::io::detail {

std::string readTextFile(const std::filesystem::path& path, std::string_view what) {
  return readInputFile(path, what);  // the one input policy (aecal/core/input_file.hpp)
}

void writeTextFile(const std::filesystem::path& path, std::string_view text) {
  writeOutputFile(path, text);  // the one output policy (aecal/io/output.hpp)
}

std::pair<std::size_t, std::size_t> lineColumn(std::string_view text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

std::string formatDouble(double v) {
  // fmt's default floating-point format is the shortest representation that round-trips
  // (Dragonbox), locale-independent.
  return fmt::format("{}", v);
}

std::string rotationProblem(const Eigen::Matrix3d& R) {
  if (!R.allFinite()) return "the rotation has non-finite entries";
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > kOrthonormalTolerance) {
    return fmt::format(
        "the rotation is not orthonormal: max |R^T R - I| = {:.3g} > {:g}; write the rotation "
        "with at least 9 significant digits (or re-orthonormalise it)",
        err, kOrthonormalTolerance);
  }
  const double det = R.determinant();
  if (det < 0) {
    return fmt::format("the rotation is a reflection (det = {:.6g}); check the axis signs", det);
  }
  return {};
}

std::string projectRecordedRotation(Eigen::Matrix3d& R, std::size_t observation,
                                    RotationRepairs& repairs) {
  if (!R.allFinite()) return "the rotation has non-finite entries";
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err <= kOrthonormalTolerance) return rotationProblem(R);  // only the determinant is left
  if (err > kRecordedRotationTolerance) {
    return fmt::format(
        "the rotation is not orthonormal: max |R^T R - I| = {:.3g}, beyond the {:g} a recorded "
        "pose may be off and still be projected to a rotation; check the pose's export (a "
        "transposed or scaled matrix?)",
        err, kRecordedRotationTolerance);
  }
  if (R.determinant() < 0) return rotationProblem(R);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();  // det +1: R was within 1e-2 of a rotation
  ++repairs.count;
  if (err > repairs.largest) {
    repairs.largest = err;
    repairs.largest_at = observation;
  }
  return {};
}

std::string RotationRepairs::warning(std::string_view source) const {
  if (count == 0) return {};
  return fmt::format(
      "{}: {} recorded rotation{} not orthonormal within {:g} (largest |R^T R - I| = {:.3g}, "
      "observation {}) {} projected to the nearest rotation",
      source, count, count == 1 ? " was" : "s were", kOrthonormalTolerance, largest, largest_at,
      count == 1 ? "and was" : "and were");
}

bool isValidUtf8(std::string_view s) { return aecal::isValidUtf8(s); }

std::string tagProblem(const std::string& tag) { return aecal::tagProblem(tag); }

std::string unitName(PointUnit unit) { return unit == PointUnit::Pixel ? "px" : "mm"; }

namespace {
void requireFinite(double v, std::size_t i, const char* field) {
  if (!std::isfinite(v)) {
    throw InvalidArgument(
        fmt::format("observation {}: {} = {} is not finite and cannot be written", i, field, v));
  }
}
/// What the readers would refuse is not written (aecal/core/bounds.hpp).
void requireBound(const std::string& problem, std::size_t i, const char* field) {
  if (!problem.empty()) {
    throw InvalidArgument(
        fmt::format("observation {}: {}: {}; it cannot be written", i, field, problem));
  }
}
}  // namespace

void validateForWrite(const Dataset& dataset) {
  const auto& o = dataset.observations;
  for (std::size_t i = 0; i < o.size(); ++i) {
    const Observation& ob = o[i];
    const Eigen::Matrix4d M = ob.base_T_tool.matrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) requireFinite(M(r, c), i, "base_T_tool");
    }
    if (M.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
      throw InvalidArgument(
          fmt::format("observation {}: base_T_tool's last row is not 0 0 0 1", i));
    }
    if (const std::string p = rotationProblem(ob.base_T_tool.linear()); !p.empty()) {
      throw InvalidArgument(fmt::format("observation {}: base_T_tool: {}", i, p));
    }
    requireFinite(ob.p_image.x(), i, "p_image.x");
    requireFinite(ob.p_image.z(), i, "p_image.z");
    requireBound(bounds::lengthProblem(ob.p_image.x()), i, "p_image.x");
    requireBound(bounds::lengthProblem(ob.p_image.z()), i, "p_image.z");
    for (int k = 0; k < 3; ++k)
      requireBound(bounds::lengthProblem(M(k, 3)), i, "base_T_tool translation");
    if (ob.p_image.y() != 0.0) {
      throw InvalidArgument(fmt::format(
          "observation {}: p_image.y = {} but the formats store p as (x, 0, z); an AE seen in "
          "the image is on the image plane, y = 0",
          i, ob.p_image.y()));
    }
    requireFinite(ob.time_s, i, "time_s");
    requireBound(bounds::timeProblem(ob.time_s), i, "time_s");
    if (ob.reading) {
      const AeReading& r = *ob.reading;
      requireFinite(r.dly_samples, i, "reading.dly_samples");
      requireFinite(r.t_s, i, "reading.t_s");
      requireBound(bounds::ntotalProblem(r.ntotal), i, "reading.ntotal");
      requireBound(bounds::esProblem(r.es, r.ntotal), i, "reading.es");
      requireBound(bounds::tcProblem(r.tc), i, "reading.tc");
      requireBound(bounds::delayProblem(r.dly_samples), i, "reading.dly_samples");
      requireBound(bounds::timeProblem(r.t_s), i, "reading.t_s");
    }
    for (const std::string& t : ob.tags) {
      if (const std::string p = tagProblem(t); !p.empty()) {
        throw InvalidArgument(fmt::format("observation {}: {}", i, p));
      }
    }
    for (const PoseGroup& g : kPoseGroups) {  // as base_T_tool (docs/formats.md)
      const std::optional<Eigen::Isometry3d>& pose = ob.*g.pose;
      if (pose) {
        const Eigen::Matrix4d T = pose->matrix();
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 4; ++c) requireFinite(T(r, c), i, g.key);
        if (T.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
          throw InvalidArgument(
              fmt::format("observation {}: {}'s last row is not 0 0 0 1", i, g.key));
        if (const std::string p = rotationProblem(pose->linear()); !p.empty())
          throw InvalidArgument(fmt::format("observation {}: {}: {}", i, g.key, p));
        for (int k = 0; k < 3; ++k)
          if (const std::string p = bounds::lengthProblem(T(k, 3)); !p.empty())
            requireBound(p, i, fmt::format("{} translation", g.key).c_str());
      }
      if (pose.has_value() != (o.front().*g.pose).has_value()) {
        throw InvalidArgument(
            fmt::format("observation {} {} {} but observation 0 {}: a data set has {}s on all "
                        "observations or none (docs/formats.md \"{}\"); it cannot be written",
                        i, pose ? "has a" : "has no", g.noun, pose ? "has none" : "has one", g.noun,
                        g.section));
      }
    }
    for (const TcSample& s : ob.tc_profile) {
      requireFinite(s.y_mm, i, "tc_profile.y_mm");
      requireBound(bounds::lengthProblem(s.y_mm), i, "tc_profile.y_mm");
      requireBound(bounds::tcProblem(s.tc), i, "tc_profile.tc");
    }
  }
  if (!isValidUtf8(dataset.provenance)) {
    throw InvalidArgument("the data set's provenance is not valid UTF-8");
  }
  const ProbeGeometry& g = dataset.probe;
  for (double v : {g.aperture_mm, g.sampling_rate_hz, g.sos_m_per_s, g.depth_mm}) {
    if (!std::isfinite(v)) throw InvalidArgument("probe geometry has a non-finite value");
  }
  for (const std::string& p :
       {bounds::elementCountProblem(g.element_count), bounds::apertureProblem(g.aperture_mm),
        bounds::samplingRateProblem(g.sampling_rate_hz), bounds::sosProblem(g.sos_m_per_s),
        bounds::depthProblem(g.depth_mm)})
    if (!p.empty()) throw InvalidArgument("probe: " + p + "; it cannot be written");
  if (dataset.truth) {
    const GroundTruth& t = *dataset.truth;
    if (!t.tool_T_image.matrix().allFinite() || !t.P_base.allFinite() ||
        !std::isfinite(t.sos_true_m_per_s) ||
        (t.marker_T_image && !t.marker_T_image->matrix().allFinite()) ||
        (t.P_tracker && !t.P_tracker->allFinite())) {
      throw InvalidArgument("ground truth has a non-finite value");
    }
    if (t.marker_T_image.has_value() != t.P_tracker.has_value()) {
      throw InvalidArgument(
          "ground truth: marker_T_image and P_tracker go together; set both or neither");
    }
  }
}

}  // namespace aecal::io::detail
