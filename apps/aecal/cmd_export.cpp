// aecal export: write a calibration where navigation software reads it (PLUS, 3D Slicer / ITK,
// ROS). The result JSON stays the canonical record; each export is read back and compared with
// X before the command reports success. Formats: aecal/io/export.hpp, docs/formats.md.
#include <chrono>
#include <cmath>
#include <ctime>
#include <string>
#include <utility>
#include <vector>

#include <fmt/core.h>
#include <CLI/CLI.hpp>

#include "aecal/core/error.hpp"
#include "aecal/core/result.hpp"
#include "aecal/io/export.hpp"
#include "aecal/io/io.hpp"
#include "aecal/io/output.hpp"
#include "commands.hpp"

namespace {

struct ExportArgs {
  std::string result;
  std::string format;
  std::string output;
  std::vector<double> spacing;    ///< [mm/px] lateral[, axial]
  std::vector<int> image_size;    ///< W, H [px]
  std::vector<double> origin_px;  ///< u, v [px]
  std::string parent = "tool0";
  std::string child = "us_image";
};

std::string nowPlusDate() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y.%m.%d %H:%M:%S", &tm);
  return buf;
}

double rmsMm(const std::vector<double>& r) {
  if (r.empty()) return 0.0;
  double s = 0;
  for (double v : r) s += v * v;
  return std::sqrt(s / static_cast<double>(r.size()));
}

aecal::io::PlusImageGeometry plusGeometry(const ExportArgs& a, const aecal::CalibrationResult& r) {
  aecal::io::PlusImageGeometry g;
  if (!a.spacing.empty()) {
    g.spacing_x_mm_per_px = a.spacing[0];
    g.spacing_z_mm_per_px = a.spacing.size() > 1 ? a.spacing[1] : a.spacing[0];
  } else if (r.scale_estimated) {
    // A pixel data set solved with --scale: the estimated scale is the pixel spacing.
    g.spacing_x_mm_per_px = r.scale(0);
    g.spacing_z_mm_per_px = r.scale(1);
  } else {
    throw aecal::InvalidArgument(
        "--format plus needs the image's pixel spacing: pass --spacing SX[,SZ] in mm/px (the "
        "result has no estimated scale to take it from)");
  }
  if (a.image_size.size() != 2) {
    throw aecal::InvalidArgument("--format plus needs --image-size W,H in pixels");
  }
  g.width_px = a.image_size[0];
  g.height_px = a.image_size[1];
  g.origin_u_px = (g.width_px - 1) / 2.0;
  g.origin_v_px = 0.0;
  if (a.origin_px.size() == 2) {
    g.origin_u_px = a.origin_px[0];
    g.origin_v_px = a.origin_px[1];
  }
  return g;
}

void runExport(const ExportArgs& a) {
  // Frame names first: nothing is read or written for a name tf2 or a URDF cannot hold.
  for (const auto& [option, name] :
       {std::pair{"--parent", &a.parent}, std::pair{"--child", &a.child}})
    if (const std::string p = aecal::io::rosFrameNameProblem(*name); !p.empty())
      throw aecal::InvalidArgument(
          fmt::format("{}: frame name {} (docs/formats.md \"Exports\")", option, p));
  const bool to_stdout = a.output.empty() || aecal::io::isStandardOutput(a.output);
  aecal::io::CommandFiles files;  // never the result itself (docs/cli.md "Output files")
  files.input(a.result, "the result (RESULT)");
  if (!to_stdout) files.output(a.output, "the export (-o)");
  files.check();
  if (!to_stdout) aecal::io::checkOutputWritable(a.output, "the export (-o)");
  const aecal::CalibrationResult r = aecal::io::readResult(a.result);
  if (!r.observability.observable || !r.summary.usable()) {
    throw aecal::InvalidArgument(fmt::format(
        "{} holds no usable calibration (observability: {}; solver: {}); solve again with more "
        "varied poses before exporting",
        a.result, r.observability.verdict, r.summary.termination));
  }
  const Eigen::Isometry3d& X = r.tool_T_image;
  // The reader bounds every number (docs/formats.md "Bounds"); what is derived from them must be
  // finite too before anything is written.
  if (!X.matrix().allFinite() || !std::isfinite(rmsMm(r.residuals_mm)))
    throw aecal::InvalidArgument(fmt::format(
        "{}: X or the RMS residual is not finite; nothing was written (solve again)", a.result));
  const aecal::io::RosFrames frames{a.parent, a.child};
  const std::string source = to_stdout ? "<stdout>" : a.output;
  std::string text;
  Eigen::Isometry3d back;
  if (a.format == "plus") {
    const auto g = plusGeometry(a, r);
    text = aecal::io::plusTransformElement(X, g, rmsMm(r.residuals_mm), nowPlusDate());
    back = aecal::io::tool_T_imageFromPlus(text, g, source);
  } else if (a.format == "tfm") {
    text = aecal::io::itkTransformFile(X);
    back = aecal::io::tool_T_imageFromItk(text, source);
  } else if (a.format == "ros") {
    text = aecal::io::rosStaticTransformYaml(X, frames);
    back = aecal::io::tool_T_imageFromRosYaml(text, source);
  } else {  // urdf (CLI11 checks the set)
    text = aecal::io::urdfJointSnippet(X, frames);
    back = aecal::io::tool_T_imageFromUrdf(text, source);
  }
  // Shortest round-trip numbers plus a few operations: 1e-9 mm / rad is far above the rounding
  // and far below anything that matters on a probe.
  const double diff = (back.matrix() - X.matrix()).cwiseAbs().maxCoeff();
  if (diff > 1e-9) {
    throw aecal::Error(
        fmt::format("internal: the {} export reads back {} away from X; please "
                    "report this with {}",
                    a.format, diff, a.result));
  }
  if (to_stdout) {
    aecal::io::writeOutputFile(std::string(aecal::io::kStandardOutput), text);
  } else {
    aecal::io::writeExportFile(a.output, text);
    fmt::print(stderr, "aecal export: wrote {} ({}; read back within {:.1e})\n", a.output, a.format,
               diff);
  }
}

const bool registered = aecal::cli::registerCommand(
    {"export", 60, [](CLI::App& app) {
       auto args = std::make_shared<ExportArgs>();
       CLI::App* cmd = app.add_subcommand(
           "export",
           "Write X (image -> tooltip) for PLUS, 3D Slicer/ITK or ROS.\n"
           "  plus : <Transform From=\"Image\" To=\"Probe\"> for a PLUS device set; PLUS's image\n"
           "         frame is in pixels from the first pixel, so give --spacing and --image-size\n"
           "  tfm  : ITK text transform; Slicer loads it as ImageToTool (RAS, to-parent)\n"
           "  ros  : YAML with a tf2 static transform (metres, quaternion) and its\n"
           "         static_transform_publisher arguments\n"
           "  urdf : a fixed <joint> snippet (xyz in m, rpy in rad)\n"
           "Example: aecal export result.json --format plus --spacing 0.1 --image-size 380,400 "
           "-o ImageToProbe.xml");
       cmd->add_option("result", args->result, "Result JSON written by 'aecal solve' or 'collect'")
           ->required();  // checked by the input policy (docs/cli.md "Input files"), exit 1
       cmd->add_option("--format,-f", args->format, "plus | tfm | ros | urdf")
           ->required()
           ->check(CLI::IsMember({"plus", "tfm", "ros", "urdf"}));
       cmd->add_option("-o,--output", args->output, "Output file (default, or -: standard output)");
       cmd->add_option("--spacing", args->spacing,
                       "plus: pixel spacing SX[,SZ] [mm/px] (default: the result's estimated "
                       "scale, for pixel data sets)")
           ->delimiter(',')
           ->expected(1, 2);
       cmd->add_option("--image-size", args->image_size, "plus: image width,height [px]")
           ->delimiter(',')
           ->expected(2);
       cmd->add_option("--origin-px", args->origin_px,
                       "plus: pixel u,v of the probe-face centre (default: middle column, row 0)")
           ->delimiter(',')
           ->expected(2);
       cmd->add_option("--parent", args->parent, "ros/urdf: tooltip frame name")
           ->capture_default_str();
       cmd->add_option("--child", args->child, "ros/urdf: image frame name")->capture_default_str();
       cmd->callback([args] { runExport(*args); });
     }});

}  // namespace
