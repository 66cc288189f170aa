#pragma once
// The report's sections (internal). Each returns one <section id="..."> with its heading;
// report.cpp puts them in order inside the page.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "aecal/core/dataset.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/core/result.hpp"
#include "aecal/core/gate.hpp"
#include "aecal/report/report.hpp"

namespace aecal::report::detail {

/// What every section needs, computed once.
struct Context {
  Context(const CalibrationResult& r, const Dataset* d, const ReportOptions& o)
      : result(r), data(d), options(o) {}

  const CalibrationResult& result;
  const Dataset* data;  ///< nullptr without a data set
  const ReportOptions& options;
  GateVerdict gate;                  ///< the quality gate's verdict (aecal/core/gate.hpp)
  std::vector<bool> rejected;        ///< per residual: rejected as an outlier
  std::optional<TruthErrors> truth;  ///< computed from data->truth, else options.truth_errors
  bool truth_from_data = false;
  std::optional<Eigen::Vector3d> P_error_mm;       ///< P - P_true, with truth in the data
  std::optional<Eigen::Vector4d> corner_sigma_mm;  ///< from the result, else the covariance

  /// "observation i" and its tags, for tooltips (unescaped: text() and title() escape).
  std::string label(std::size_t i) const;
  /// The escaped sentence shown where per-observation data are needed but absent.
  std::string noDataNote() const;
};

Context makeContext(const CalibrationResult& result, const Dataset* data,
                    const ReportOptions& options);

std::string summarySection(const Context& c);
std::string calibrationSection(const Context& c);
std::string observabilitySection(const Context& c);
std::string residualsSection(const Context& c);
std::string imagePositionsSection(const Context& c);
std::string poseCoverageSection(const Context& c);
std::string cornerSection(const Context& c);
std::string tcProfilesSection(const Context& c);
std::string convergenceSection(const Context& c);
std::string truthSection(const Context& c);
std::string inputsSection(const Context& c);

}  // namespace aecal::report::detail
