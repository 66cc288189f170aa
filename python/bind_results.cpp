// What the Python module does with data sets and results (docs/python.md): aecal.solve with the
// options of 'aecal solve' and the result it returns (aecal.Result, aecal.Summary,
// aecal.Observability); aecal.evaluate and the paper's metrics (reconstruction precision,
// cross-evaluation, corner repeatability), as 'aecal evaluate'; aecal.export, as 'aecal export'.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "aecal/core/error.hpp"
#include "aecal/core/gate.hpp"
#include "aecal/io/export.hpp"
#include "aecal/io/result_io.hpp"
#include "module.hpp"

namespace aecal::python {

namespace {

PyResult solve(const py::object& data, const std::string& solver, const std::string& engine,
               bool scale, const std::string& robust, double robust_scale, const std::string& frame,
               const py::object& init, const py::object& sigma, const std::string& outliers,
               const std::string& noise, const std::string& directivity, int bootstrap,
               bool leave_one_out, std::uint64_t seed,
               double max_corner_sigma, double max_rotation_sigma, double max_scale_ratio,
               double max_noise_ratio, const std::string& pose, const py::object& tracker_sigma) {
  aecal::SolveOptions o;
  o.pose = pose;
  if (!tracker_sigma.is_none()) o.tracker_sigma_mm = tracker_sigma.cast<double>();
  o.gate.max_corner_sigma_mm = max_corner_sigma;
  o.gate.max_rotation_sigma_deg = max_rotation_sigma;
  o.gate.max_scale_ratio = max_scale_ratio;
  o.gate.max_noise_ratio = max_noise_ratio;
  o.solver = solver;
  o.engine = engine;
  o.scale = scale;
  o.robust = robust;
  o.robust_scale = robust_scale;
  o.frame = frame;
  o.outliers = outliers;
  o.noise = noise;
  o.directivity = directivity;
  o.bootstrap = bootstrap;
  o.leave_one_out = leave_one_out;
  o.seed = seed;
  if (py::isinstance<py::str>(sigma)) {
    o.sigma = aecal::parseNoiseSigmas(sigma.cast<std::string>());
  } else if (!sigma.is_none()) {
    const auto v = sigma.cast<std::vector<double>>();
    if (v.size() != 3) {
      throw aecal::InvalidArgument("sigma has " + std::to_string(v.size()) +
                                   " values; give three in mm as (LAT, ELEV, AX), e.g. "
                                   "(0.1, 0.3, 0.05)");
    }
    o.sigma = aecal::NoiseSigmas{v[0], v[1], v[2]};
  }
  std::string init_name = "closed-form";
  if (py::isinstance<PyResult>(init)) {
    o.init = "given";
    o.init_tool_T_image = init.cast<PyResult>().r.tool_T_image;
    init_name = "given";
  } else if (py::isinstance<py::str>(init) && (init.cast<std::string>() == "identity" ||
                                               init.cast<std::string>() == "closed-form")) {
    o.init = init_name = init.cast<std::string>();
  } else if (isPath(init)) {
    o.init = "given";
    init_name = pathString(init);
    if (!std::filesystem::exists(init_name)) {  // the CLI's message (apps/aecal/cmd_solve.cpp)
      throw aecal::IoError("--init '" + init_name +
                           "': not 'identity', 'closed-form' or an existing result file");
    }
    o.init_tool_T_image = aecal::io::readResult(init_name).tool_T_image;
  } else {
    o.init = "given";
    o.init_tool_T_image = isometryFrom(init, "init");
    init_name = "given";
  }
  std::string sha;
  const aecal::Dataset d = datasetArg(data, &sha);
  PyResult out;
  {
    py::gil_scoped_release release;  // the solve can take seconds (bootstrap)
    aecal::SolveOutcome s = aecal::solveDataset(d, o);
    out.r = std::move(s.result);
    out.bootstrap = std::move(s.bootstrap);
    out.leave_one_out = std::move(s.leave_one_out);
    out.truth_errors = s.truth_errors;
  }
  out.r.input_sha256 = sha;
  out.source = isPath(data) ? "the result of " + pathString(data) : "the result";
  out.extra["provenance"] = {{"command", "aecal.solve (Python)"},
                             {"data", isPath(data) ? pathString(data) : "<arrays>"},
                             {"solver", solver},
                             {"init", init_name},
                             {"robust", robust},
                             {"frame", frame},
                             {"noise", noise},
                             {"engine", engine},
                             {"pose", pose}};
  return out;
}

}  // namespace

void bindSolve(py::module_& m) {
  py::class_<aecal::Observability>(m, "Observability",
                                   "Whether the data determine X: in words and as numbers.")
      .def_readonly("observable", &aecal::Observability::observable)
      .def_readonly("verdict", &aecal::Observability::verdict)
      .def_readonly("message", &aecal::Observability::message)
      .def_property_readonly(
          "singular_values",
          [](const aecal::Observability& o) { return vector(o.singular_values); })
      .def_readonly("condition_number", &aecal::Observability::condition_number)
      .def_readonly("threshold", &aecal::Observability::threshold)
      .def("__repr__",
           [](const aecal::Observability& o) { return "<aecal.Observability " + o.verdict + ">"; });

  py::class_<aecal::SolverSummary>(m, "Summary", "How a solver run ended.")
      .def_readonly("solver", &aecal::SolverSummary::solver)
      .def_readonly("converged", &aecal::SolverSummary::converged)
      .def_readonly("iterations", &aecal::SolverSummary::iterations)
      .def_readonly("initial_cost", &aecal::SolverSummary::initial_cost)
      .def_readonly("final_cost", &aecal::SolverSummary::final_cost)
      .def_readonly("termination", &aecal::SolverSummary::termination)
      .def_readonly("message", &aecal::SolverSummary::message)
      .def_readonly("wall_time_s", &aecal::SolverSummary::wall_time_s)
      .def_property_readonly("cost_history",
                             [](const aecal::SolverSummary& s) { return vector(s.cost_history); })
      .def("__repr__", [](const aecal::SolverSummary& s) {
        return "<aecal.Summary " + s.solver + ": " + s.termination + ">";
      });

  py::class_<PyResult>(m, "Result", "A calibration: X, P, uncertainty and diagnostics.")
      .def_property_readonly(
          "X",
          [](const PyResult& p) { return fromEigen(Eigen::Matrix4d(p.r.tool_T_image.matrix())); },
          "X = tool_T_image (image -> tooltip), (4, 4) [mm]")
      .def_property_readonly(
          "P", [](const PyResult& p) { return vector(Eigen::Vector3d(p.r.P_base)); },
          "The AE in the robot base, (3,) [mm]")
      .def_property_readonly(
          "scale", [](const PyResult& p) { return vector(Eigen::Vector2d(p.r.scale)); },
          "(lateral, axial) scale of p; the pixel spacing [mm/px] for px data")
      .def_property_readonly("scale_estimated",
                             [](const PyResult& p) { return p.r.scale_estimated; })
      .def_property_readonly(
          "covariance_X", [](const PyResult& p) { return optionalArray(p.r.covariance_X); },
          "(6, 6) on (rho [mm], omega [rad]), right perturbation; or None")
      .def_property_readonly("covariance_P",
                             [](const PyResult& p) { return optionalArray(p.r.covariance_P); })
      .def_property_readonly(
          "corner_sigma_mm", [](const PyResult& p) { return optionalArray(p.r.corner_sigma_mm); },
          "Predicted 1-sigma of the image corners A-D [mm], or None")
      .def_property_readonly("observability", [](const PyResult& p) { return p.r.observability; })
      .def_property_readonly("summary", [](const PyResult& p) { return p.r.summary; })
      .def_property_readonly(
          "pose", [](const PyResult& p) { return std::string(aecal::toString(p.r.pose)); },
          "'robot' (X = tool_T_image) or 'tracker' (X = marker_T_image), the pose used as B")
      .def_property_readonly("stages", [](const PyResult& p) { return p.r.stages; })
      .def_property_readonly("residuals_mm",
                             [](const PyResult& p) { return vector(p.r.residuals_mm); })
      .def_property_readonly("rejected", [](const PyResult& p) { return p.r.rejected; })
      .def_property_readonly("input_sha256", [](const PyResult& p) { return p.r.input_sha256; })
      .def_property_readonly(
          "usable",
          [](const PyResult& p) { return p.r.observability.observable && p.r.summary.usable(); })
      .def_property_readonly("warnings", [](const PyResult& p) { return p.r.warnings; })
      .def_property_readonly(
          "gate",
          [](const PyResult& p) {
            const aecal::GateVerdict v = aecal::applyGate(p.r);
            py::dict d;
            d["verdict"] = aecal::toString(v.level);
            d["usable"] = v.usable();
            d["headline"] = v.headline;
            d["reasons"] = v.reasons;
            d["worst_corner_sigma_mm"] = v.worst_corner_sigma_mm;
            d["rotation_sigma_deg"] = v.rotation_sigma_deg;
            d["max_corner_sigma_mm"] = v.criteria.max_corner_sigma_mm;
            d["max_rotation_sigma_deg"] = v.criteria.max_rotation_sigma_deg;
            d["max_scale_ratio"] = v.criteria.max_scale_ratio;
            d["noise_ratio"] = v.noise_ratio;
            d["max_noise_ratio"] = v.criteria.max_noise_ratio;
            return d;
          },
          "The quality gate's verdict (docs/solvers.md): 'usable', 'marginal' or 'not usable', "
          "with the headline, the reasons, the sigmas and their bounds.")
      .def_property_readonly("bootstrap", [](const PyResult& p) { return spread(p.bootstrap); })
      .def_property_readonly("leave_one_out",
                             [](const PyResult& p) { return spread(p.leave_one_out); })
      .def_property_readonly("truth_errors",
                             [](const PyResult& p) -> py::object {
                               if (!p.truth_errors) return py::none();
                               return truthDict(*p.truth_errors);
                             })
      .def(
          "write",
          [](const PyResult& p, const py::object& path) {
            aecal::io::writeResult(p.r, pathString(path), p.extra);
          },
          py::arg("path"), "Writes the result JSON (docs/formats.md).")
      .def("__repr__", [](const PyResult& p) {
        return "<aecal.Result " + p.r.summary.solver + ": " + p.r.summary.termination + ", " +
               p.r.observability.verdict + ">";
      });

  m.def(
      "read_result",
      [](const py::object& path) {
        PyResult out;
        out.source = pathString(path);
        out.r = aecal::io::readResult(out.source);
        return out;
      },
      py::arg("path"), "Reads a result JSON written by 'aecal solve -o' or Result.write.");

  m.def("solve", &solve, py::arg("data"), py::kw_only(), py::arg("solver") = "auto",
        py::arg("engine") = "dense-lm", py::arg("scale") = false, py::arg("robust") = "none",
        py::arg("robust_scale") = 3.0, py::arg("frame") = "image", py::arg("init") = "closed-form",
        py::arg("sigma") = py::none(), py::arg("outliers") = "auto", py::arg("noise") = "auto",
        py::arg("directivity") = "correct", py::arg("bootstrap") = 0, py::arg("leave_one_out") = false, py::arg("seed") = 1,
        py::arg("max_corner_sigma") = aecal::GateCriteria{}.max_corner_sigma_mm,
        py::arg("max_rotation_sigma") = aecal::GateCriteria{}.max_rotation_sigma_deg,
        py::arg("max_scale_ratio") = aecal::GateCriteria{}.max_scale_ratio,
        py::arg("max_noise_ratio") = aecal::GateCriteria{}.max_noise_ratio,
        py::arg("pose") = "robot", py::arg("tracker_sigma") = py::none(),
        "Solves a data set (aecal.Dataset or a path) for X, with the options of 'aecal solve' "
        "(docs/cli.md). init: 'identity', 'closed-form', a result path, an aecal.Result or a "
        "(4, 4) array. sigma: (LAT, ELEV, AX) [mm] or 'LAT,ELEV,AX'. Returns an aecal.Result "
        "also when the data cannot determine X (result.observability.observable is False). "
        "max_corner_sigma [mm], max_rotation_sigma [deg], max_scale_ratio, max_noise_ratio: the "
        "quality gate's "
        "bounds (result.gate). pose: 'robot' (B = base_T_tool) or 'tracker' (B = the data set's "
        "tracker_T_marker: X in the tracked marker's frame, P in the tracker's; tracker_sigma "
        "[mm], the tracker's noise in the stated sigmas, default 0.25), as 'aecal solve --pose'.");
}

void bindEvaluate(py::module_& m) {
  py::class_<PyEvaluation>(m, "Evaluation",
                           "Calibrations (rows a) on data sets (columns b), as 'aecal evaluate'.")
      .def_property_readonly("norm_rp_mm",
                             [](const PyEvaluation& e) {
                               const Eigen::MatrixXd& T = e.ev.norm_rp_mm;
                               return matrix(T.data(), T.rows(), T.cols(), true);
                             })
      .def_property_readonly(
          "rp_mm",
          [](const PyEvaluation& e) {
            const auto A = static_cast<py::ssize_t>(e.ev.rp_mm.size());
            const auto B = A ? static_cast<py::ssize_t>(e.ev.rp_mm[0].size()) : 0;
            Array a({A, B, py::ssize_t{3}});
            auto u = a.mutable_unchecked<3>();
            for (py::ssize_t i = 0; i < A; ++i) {
              for (py::ssize_t j = 0; j < B; ++j) {
                for (int k = 0; k < 3; ++k) {
                  u(i, j, k) =
                      e.ev.rp_mm[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)](k);
                }
              }
            }
            return a;
          })
      .def_property_readonly(
          "corner_repeatability_mm",
          [](const PyEvaluation& e) { return optionalArray(e.ev.corner_repeatability_mm); })
      .def_property_readonly("usable_calibrations",
                             [](const PyEvaluation& e) { return e.ev.usable_calibrations; })
      .def_property_readonly("truth_errors",
                             [](const PyEvaluation& e) {
                               py::list out;
                               for (const auto& t : e.ev.truth_errors) {
                                 py::dict d = truthDict(t.errors);
                                 d["calibration"] = e.calibration_names[t.calibration];
                                 d["dataset"] = e.dataset_names[t.dataset];
                                 out.append(d);
                               }
                               return out;
                             })
      .def_property_readonly("warnings", [](const PyEvaluation& e) { return e.ev.warnings; });

  m.def(
      "evaluate",
      [](const py::list& calibrations, const py::list& datasets) {
        std::vector<aecal::CalibrationResult> cs;
        std::vector<aecal::Dataset> ds;
        PyEvaluation out;
        for (std::size_t i = 0; i < calibrations.size(); ++i) {
          cs.push_back(resultArg(calibrations[i]).r);
          out.calibration_names.push_back(nameOf(calibrations[i], "calibration", i));
        }
        for (std::size_t i = 0; i < datasets.size(); ++i) {
          ds.push_back(datasetArg(datasets[i]));
          out.dataset_names.push_back(nameOf(datasets[i], "data set", i));
        }
        out.ev = aecal::evaluateCalibrations(cs, out.calibration_names, ds, out.dataset_names);
        return out;
      },
      py::arg("calibrations"), py::arg("datasets"),
      "Evaluates calibrations (aecal.Result or result paths) on data sets (aecal.Dataset or "
      "paths): the cross-evaluation norm(RP) table, per-axis RP, corner repeatability, truth "
      "errors and warnings, as 'aecal evaluate' (docs/cli.md).");

  m.def(
      "reconstruction_precision",
      [](const py::object& result, const py::object& data) {
        return vector(Eigen::Vector3d(
            aecal::reconstructionPrecisionMm(datasetArg(data).observations, resultArg(result).r)));
      },
      py::arg("result"), py::arg("data"),
      "RP: per-axis sample std of B_i X p_i over the data set, (3,) [mm]; norm it for norm(RP).");
  m.def(
      "cross_evaluation",
      [](const py::list& calibrations, const py::list& datasets) {
        std::vector<aecal::CalibrationResult> cs;
        std::vector<std::vector<aecal::Observation>> ds;
        for (const auto& c : calibrations) cs.push_back(resultArg(c).r);
        for (const auto& d : datasets) ds.push_back(datasetArg(d).observations);
        const Eigen::MatrixXd T = aecal::crossEvaluationMm(cs, ds);
        return matrix(T.data(), T.rows(), T.cols(), true);
      },
      py::arg("calibrations"), py::arg("datasets"),
      "norm(RP) [mm] of calibration a (row) on data set b (column), the paper's Table 1.");
  m.def(
      "corner_repeatability",
      [](const py::list& calibrations, const std::optional<aecal::ProbeGeometry>& probe) {
        std::vector<Eigen::Isometry3d> Xs;
        for (const auto& c : calibrations) {
          Xs.push_back(py::isinstance<PyResult>(c) || isPath(c) ? resultArg(c).r.tool_T_image
                                                                : isometryFrom(c, "a calibration"));
        }
        return vector(Eigen::Matrix<double, 4, 1>(
            aecal::cornerRepeatabilityMm(Xs, probe.value_or(aecal::ProbeGeometry{}))));
      },
      py::arg("calibrations"), py::arg("probe") = py::none(),
      "Per image corner A-D, the norm of the per-axis std of X_k c [mm] over the calibrations "
      "(aecal.Result, result paths or (4, 4) arrays), the paper's Table 2.");

  m.def(
      "export",
      [](const py::object& result, const std::string& format, const py::object& output,
         const std::vector<double>& spacing, const std::vector<int>& image_size,
         const std::vector<double>& origin_px, const std::string& plus_to,
         const std::string& plus_mark, const std::string& parent, const std::string& child,
         const std::string& date, bool force) {
        const PyResult r = resultArg(result);
        aecal::io::ExportOptions o;
        o.format = format;
        o.spacing_mm_per_px = spacing;
        o.image_size_px = image_size;
        o.origin_px = origin_px;
        o.plus_to = plus_to;
        o.plus_mark = plus_mark;
        o.frames = {parent, child};
        o.date = date;
        o.force = force;
        const std::string text = aecal::io::exportCalibration(r.r, o, r.source);
        if (!output.is_none()) aecal::io::writeExportFile(pathString(output), text);
        return text;
      },
      py::arg("result"), py::arg("format"), py::arg("output") = py::none(), py::kw_only(),
      py::arg("spacing") = std::vector<double>{}, py::arg("image_size") = std::vector<int>{},
      py::arg("origin_px") = std::vector<double>{},
      py::arg("plus_to") = std::string(aecal::io::kPlusDefaultToFrame),
      py::arg("plus_mark") = std::string("last"), py::arg("parent") = aecal::io::RosFrames{}.parent,
      py::arg("child") = aecal::io::RosFrames{}.child, py::arg("date") = "",
      py::arg("force") = false,
      "Exports X as 'aecal export' does: format 'tfm' (3D Slicer / ITK), 'plus' (needs "
      "image_size=(W, H) and spacing unless the result estimated it), 'ros' or 'urdf'. The text "
      "is read back and checked against X; written to `output` if given, and returned. A result "
      "the quality gate calls not usable raises aecal.NotUsableError unless force=True.");
}

}  // namespace aecal::python
