// Coverage of the predicted uncertainty: for each condition, over --sets simulated data sets,
// the ratio of the RMS true corner error |X c_k - X_true c_k| (over sets and the 4 corners) to
// the mean predicted corner sigma (corner_sigma_mm, the norm of the per-axis sigma, so the
// ratio is 1 when the prediction is calibrated). Target (issue 13): every ratio in
// [0.8, 1.25]. Also the bootstrap's corner spread against the prediction on a subset.
//
//   bench_coverage [--sets N] [--bootstrap-sets M] [--bootstrap N] [--only SUBSTRING]
//
// Conditions: `aecal collect --sim` (quick / full protocol, fast / paper strategy), `aecal
// simulate` (quick / full) with the default solve, with `solve --scale`, and with the 1540
// m/s SOS error (--assumed-sos 1540); the synthetic generator with isotropic 0.1 mm image
// noise, and with 1 in 8 observations moved by 3-6 mm (outliers). docs/benchmarks.md.
//
// Diagnostics (environment; docs/benchmarks.md "Coverage", docs/solvers.md "Mid-plane
// systematic"): AECAL_COVERAGE_VERBOSE=1 prints, per condition, X's error in its image frame
// (mean, RMS, predicted), the data's own error (true AE position in the recorded image frame
// minus the localised one) and its elevational part against depth and against the directivity
// regressor theta_x sigma_b(z)^2 / z. AECAL_COVERAGE_SHUFFLE=xyz permutes the data error on the
// named axes across each set's observations (same distribution, no tie to the geometry);
// AECAL_COVERAGE_FLAT_DIRECTIVITY=1 and AECAL_COVERAGE_TC_NOISE=<scale> change the simulated
// AE of the collections (a flat directivity; the counting noise's scale).
// AECAL_COVERAGE_NO_DIRECTIVITY_CORRECTION=1 solves the collections without the directivity
// correction (docs/solvers.md "Directivity correction"): the whole shift counted as uncertainty.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <fmt/core.h>

#include <Eigen/SVD>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/sim/physics.hpp"
#include "aecal/sim/simulate.hpp"
#include "aecal/sim/world.hpp"
#include "aecal/solve/bootstrap.hpp"
#include "aecal/solve/pipeline.hpp"
#include "aecal_test/sim_collect.hpp"
#include "aecal_test/synthetic.hpp"

namespace fs = std::filesystem;
using namespace aecal;

namespace {

/// One data set of a condition and the options to solve it with.
struct Case {
  Dataset data;
  PipelineOptions options;
};

using Maker = std::function<std::optional<Case>(std::uint64_t seed)>;

std::optional<Case> collected(const Protocol& protocol, const std::string& strategy,
                              std::uint64_t seed, const fs::path& dir) {
  sim::SimConfig cfg;
  cfg.seed = seed;
  if (std::getenv("AECAL_COVERAGE_FLAT_DIRECTIVITY")) cfg.ae.directivity_at_cutoff = 1.0;
  if (const char* n = std::getenv("AECAL_COVERAGE_TC_NOISE")) cfg.ae.tc_noise_scale = std::atof(n);
  sim::World world(cfg);
  const collect::CollectOptions opt = test::optionsFor(world, strategy);
  const fs::path journal = dir / fmt::format("cov-{}-{}-{}.jsonl", protocol.name, strategy, seed);
  fs::remove(journal);
  std::optional<Case> out;
  {
    collect::JournalWriter w =
        collect::JournalWriter::create(journal, protocol, world.teach(), opt.probe, strategy, {});
    collect::Collector c(world.robot(), world.ae(), world.clock(), protocol, world.teach(), opt, w);
    const collect::CollectReport rep = c.run(nullptr, nullptr);
    if (rep.status == collect::Status::Completed) {
      Case k;
      k.data.observations = c.observations();
      k.data.probe = opt.probe;
      k.data.truth = world.groundTruth();
      if (std::getenv("AECAL_COVERAGE_NO_DIRECTIVITY_CORRECTION")) k.options.correct_directivity = false;
      out = std::move(k);
    }
  }
  fs::remove(journal);
  return out;
}

std::optional<Case> simulated(const Protocol& protocol, std::uint64_t seed,
                              std::optional<double> assumed_sos, bool scale) {
  sim::SimConfig cfg;
  cfg.seed = seed;
  // As `aecal simulate` does: the water's SOS unless --assumed-sos.
  cfg.probe.sos_m_per_s =
      assumed_sos ? *assumed_sos : waterSpeedOfSoundMPerS(cfg.water.temperature_c);
  sim::World world(cfg);
  Case k;
  k.data = sim::simulateDataset(world, protocol);
  k.options.estimate_scale = scale;
  return k;
}

std::optional<Case> synthetic(std::uint64_t seed, int count, const NoiseSigmas& noise,
                              std::size_t outlier_every) {
  test::SyntheticOptions so;
  so.count = count;
  so.seed = seed;
  so.sigma_lateral_mm = noise.lateral_mm;
  so.sigma_elevational_mm = noise.elevational_mm;
  so.sigma_axial_mm = noise.axial_mm;
  Case k;
  k.data = test::makeSynthetic(so);
  if (outlier_every > 0) {
    std::mt19937_64 rng(seed * 7919 + 1);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t i = 0; i < k.data.observations.size(); i += outlier_every) {
      const double a = 2.0 * M_PI * u(rng), len = 3.0 + 3.0 * u(rng);
      k.data.observations[i].p_image += len * Eigen::Vector3d(std::cos(a), 0.0, std::sin(a));
    }
  }
  return k;
}

struct Row {
  std::string name;
  int sets = 0, failed = 0, solved = 0;
  double sum_sq_err = 0, sum_sigma = 0;  // over sets x 4 corners
  double sum_err = 0;
  int scale_flagged = 0, estimated_noise = 0, ransac_runs = 0, rejected = 0;
  /// Error of X in its own image frame, X_true^-1 X: translation [mm] and rotation vector
  /// [mrad], summed and squared-summed over sets (a mean far from 0 is an error shared by
  /// every collection: a bias no covariance from the residuals can see).
  Eigen::Vector3d sum_t = Eigen::Vector3d::Zero(), sum_tt = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_w = Eigen::Vector3d::Zero(), sum_ww = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_sig_t = Eigen::Vector3d::Zero(), sum_sig_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_noise = Eigen::Vector3d::Zero();
  /// Per observation: the true AE position in the recorded image frame minus the localised
  /// one, (B_i X_true)^-1 P_true - p_i, summed over every observation of every set, with its
  /// depth z (a mean far from 0 is an error of the data; a mean near 0 with a biased X is one
  /// of the solve).
  Eigen::Vector3d sum_e = Eigen::Vector3d::Zero(), sum_ee = Eigen::Vector3d::Zero();
  double n_obs = 0, sum_z = 0, sum_zz = 0, sum_z_ey = 0;
  double sum_gg = 0, sum_g_ey = 0;  // the directivity regressor g = theta sigma_b(z)^2 / z
  double ratio() const {
    return std::sqrt(sum_sq_err / (4.0 * solved)) / (sum_sigma / (4.0 * solved));
  }
};

Row runCondition(const std::string& name, const Maker& make, int sets) {
  Row row;
  row.name = name;
  for (int s = 1; s <= sets; ++s) {
    ++row.sets;
    std::optional<Case> c = make(static_cast<std::uint64_t>(s));
    if (!c || !c->data.truth) {
      ++row.failed;
      continue;
    }
    if (const char* sh = std::getenv("AECAL_COVERAGE_SHUFFLE")) {
      // Diagnostic: permute the data error on the named axes across the set's observations
      // (same distribution, no tie to the geometry).
      std::vector<Observation>& obs = c->data.observations;
      std::vector<Eigen::Vector3d> pt, e;
      for (const Observation& ob : obs) {
        pt.push_back((ob.base_T_tool * c->data.truth->tool_T_image).inverse() *
                     c->data.truth->P_base);
        e.push_back(pt.back() - ob.p_image);
      }
      std::mt19937_64 rng(static_cast<std::uint64_t>(s) * 31 + 7);
      for (int a = 0; a < 3; ++a) {
        if (std::string(sh).find("xyz"[a]) == std::string::npos) continue;
        std::vector<double> v;
        for (const auto& x : e) v.push_back(x[a]);
        std::shuffle(v.begin(), v.end(), rng);
        for (std::size_t i = 0; i < obs.size(); ++i) e[i][a] = v[i];
      }
      for (std::size_t i = 0; i < obs.size(); ++i) obs[i].p_image = pt[i] - e[i];
    }
    const CalibrationResult r = calibrate(c->data, c->options);
    if (!r.summary.converged || !r.corner_sigma_mm) {
      ++row.failed;
      continue;
    }
    ++row.solved;
    const auto corners = c->data.probe.corners();
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d& ck = corners[static_cast<std::size_t>(k)];
      const double e = (r.tool_T_image * ck - c->data.truth->tool_T_image * ck).norm();
      row.sum_sq_err += e * e;
      row.sum_err += e;
      row.sum_sigma += (*r.corner_sigma_mm)[k];
    }
    {
      const Eigen::Isometry3d D = c->data.truth->tool_T_image.inverse() * r.tool_T_image;
      const Eigen::AngleAxisd aa(D.linear());
      const Eigen::Vector3d t = D.translation(), w = 1e3 * aa.angle() * aa.axis();
      row.sum_t += t;
      row.sum_tt += t.cwiseProduct(t);
      row.sum_w += w;
      row.sum_ww += w.cwiseProduct(w);
      row.sum_sig_t += r.covariance_X->diagonal().head<3>().cwiseSqrt();
      row.sum_sig_w += 1e3 * r.covariance_X->diagonal().tail<3>().cwiseSqrt();
      if (r.noise_model) row.sum_noise += r.noise_model->used_mm;
    }
    Eigen::Matrix3d Rsum = Eigen::Matrix3d::Zero();
    for (const Observation& ob : c->data.observations)
      Rsum += ob.base_T_tool.linear() * c->data.truth->tool_T_image.linear();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(Rsum, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d Rbar = svd.matrixU() * svd.matrixV().transpose();
    for (const Observation& ob : c->data.observations) {
      const Eigen::AngleAxisd d(Rbar.transpose() * ob.base_T_tool.linear() *
                                c->data.truth->tool_T_image.linear());
      const double zz = ob.p_image.z(), sb = sim::elevationalSigmaMm(sim::BeamConfig{}, zz);
      const double g = (d.angle() * d.axis()).x() * sb * sb / zz;
      const Eigen::Vector3d pt =
          (ob.base_T_tool * c->data.truth->tool_T_image).inverse() * c->data.truth->P_base;
      row.sum_gg += g * g;
      row.sum_g_ey += g * pt.y();
    }
    for (const Observation& ob : c->data.observations) {
      const Eigen::Vector3d p_true =
          (ob.base_T_tool * c->data.truth->tool_T_image).inverse() * c->data.truth->P_base;
      const Eigen::Vector3d e = p_true - ob.p_image;
      row.sum_e += e;
      row.sum_ee += e.cwiseProduct(e);
      row.n_obs += 1;
      row.sum_z += ob.p_image.z();
      row.sum_zz += ob.p_image.z() * ob.p_image.z();
      row.sum_z_ey += ob.p_image.z() * e.y();
    }
    if (r.scale_test && r.scale_test->significant) ++row.scale_flagged;
    if (r.noise_model && r.noise_model->model == "estimated") ++row.estimated_noise;
    for (const SolverSummary& st : r.stages) row.ransac_runs += st.solver == "ransac" ? 1 : 0;
    row.rejected += static_cast<int>(r.rejected.size());
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  int sets = 200, boot_sets = 40, boot = 200;
  std::string only;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--sets") sets = std::atoi(argv[i + 1]);
    if (a == "--bootstrap-sets") boot_sets = std::atoi(argv[i + 1]);
    if (a == "--bootstrap") boot = std::atoi(argv[i + 1]);
    if (a == "--only") only = argv[i + 1];
  }
  const fs::path dir = fs::temp_directory_path();
  const std::clock_t cpu0 = std::clock();
  const Protocol quick = quickProtocol(), full = fullProtocol();
  const NoiseSigmas iso{0.1, 0.1, 0.1};
  const NoiseSigmas model{0.1, 0.3, 0.05};
  std::vector<std::pair<std::string, Maker>> conditions = {
      {"collect --sim, quick, fast",
       [&](std::uint64_t s) { return collected(quick, "fast", s, dir); }},
      {"collect --sim, full, fast",
       [&](std::uint64_t s) { return collected(full, "fast", s, dir); }},
      {"collect --sim, quick, --strategy paper",
       [&](std::uint64_t s) { return collected(quick, "paper", s, dir); }},
      {"collect --sim, full, --strategy paper",
       [&](std::uint64_t s) { return collected(full, "paper", s, dir); }},
      {"simulate --protocol full + solve --scale",
       [&](std::uint64_t s) { return simulated(full, s, std::nullopt, true); }},
      {"simulate --protocol full + default solve",
       [&](std::uint64_t s) { return simulated(full, s, std::nullopt, false); }},
      {"simulate --protocol quick + default solve",
       [&](std::uint64_t s) { return simulated(quick, s, std::nullopt, false); }},
      {"simulate --protocol full --assumed-sos 1540 + default solve",
       [&](std::uint64_t s) { return simulated(full, s, 1540.0, false); }},
      {"synthetic 14, isotropic 0.1 mm noise",
       [&](std::uint64_t s) { return synthetic(s, 14, iso, 0); }},
      {"synthetic 50, isotropic 0.1 mm noise",
       [&](std::uint64_t s) { return synthetic(s, 50, iso, 0); }},
      {"synthetic 50, noise (0.1, 0.3, 0.05), 1 in 8 outliers of 3-6 mm",
       [&](std::uint64_t s) { return synthetic(s, 50, model, 8); }},
  };
  fmt::print("Coverage of the predicted corner sigma, {} data sets per condition (seeds 1-{}).\n\n",
             sets, sets);
  fmt::print(
      "| data and solve | solved | RMS true corner error [mm] | mean predicted sigma [mm] | "
      "ratio | noise estimated | scale flagged | RANSAC runs | rejected |\n"
      "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (const auto& [name, make] : conditions) {
    if (!only.empty() && name.find(only) == std::string::npos) continue;
    const Row r = runCondition(name, make, sets);
    if (r.solved == 0) {
      fmt::print("| {} | 0/{} | | | | | | | |\n", name, r.sets);
      continue;
    }
    fmt::print("| {} | {}/{} | {:.3f} | {:.3f} | **{:.2f}** | {} | {} | {} | {} |\n", name,
               r.solved, r.sets, std::sqrt(r.sum_sq_err / (4.0 * r.solved)),
               r.sum_sigma / (4.0 * r.solved), r.ratio(), r.estimated_noise, r.scale_flagged,
               r.ransac_runs, r.rejected);
    if (std::getenv("AECAL_COVERAGE_VERBOSE")) {
      const double n = r.solved;
      auto v = [](const Eigen::Vector3d& x) {
        return fmt::format("({:.3f}, {:.3f}, {:.3f})", x[0], x[1], x[2]);
      };
      const Eigen::Vector3d mt = r.sum_t / n, mw = r.sum_w / n;
      fmt::print(stderr,
                 "{}:\n  translation error in the image frame: mean {} rms {} predicted {} mm\n"
                 "  rotation error: mean {} rms {} predicted {} mrad\n  noise used {} mm\n",
                 name, v(mt), v((r.sum_tt / n).cwiseSqrt()), v(r.sum_sig_t / n), v(mw),
                 v((r.sum_ww / n).cwiseSqrt()), v(r.sum_sig_w / n), v(r.sum_noise / n));
      const double m = r.n_obs, mz = r.sum_z / m;
      const Eigen::Vector3d me = r.sum_e / m;
      const double slope = (r.sum_z_ey / m - mz * me.y()) / (r.sum_zz / m - mz * mz);
      fmt::print(stderr,
                 "  data error (true - localised, image frame) over {} observations: mean {} rms "
                 "{} mm; elevational error vs depth: slope {:.4f} mm/mm at mean depth {:.1f} mm\n",
                 m, v(me), v((r.sum_ee / m).cwiseSqrt()), slope, mz);
      fmt::print(stderr, "  elevational error vs theta_x sigma_b(z)^2 / z: coefficient {:.3f}\n",
                 r.sum_g_ey / r.sum_gg);
    }
    std::fflush(stdout);
  }

  // Bootstrap spread against the prediction (the same data sets' mean).
  if (boot_sets > 0 && (only.empty() || std::string("bootstrap").find(only) != std::string::npos)) {
    fmt::print(
        "\nBootstrap ({} resamples) corner spread vs predicted corner sigma without the mid-plane "
        "systematic, {} data sets:\n\n"
        "| data | mean bootstrap sigma [mm] | mean predicted sigma [mm] | ratio |\n"
        "| --- | ---: | ---: | ---: |\n",
        boot, boot_sets);
    const std::vector<std::pair<std::string, Maker>> bconds = {conditions[1], conditions[5],
                                                               conditions[9]};
    for (const auto& [name, make] : bconds) {
      double sb = 0, sp = 0;
      int used = 0;
      for (int s = 1; s <= boot_sets; ++s) {
        std::optional<Case> c = make(static_cast<std::uint64_t>(s));
        if (!c) continue;
        // Resampling observations cannot see an error they all share: compare with the
        // prediction without the mid-plane systematic (the same data without their TC
        // profiles, docs/solvers.md "Mid-plane systematic").
        for (Observation& ob : c->data.observations) ob.tc_profile.clear();
        const CalibrationResult r = calibrate(c->data, c->options);
        if (!r.summary.converged || !r.corner_sigma_mm) continue;
        RefineOptions ro = c->options.refine;
        ro.estimate_scale = r.scale_estimated;
        ro.probe = c->data.probe;
        if (r.noise_model) {
          const Eigen::Vector3d& w = r.noise_model->weights_mm;
          ro.sigma = {w[0], w[1], w[2]};
        }
        const CornerSpread b =
            bootstrapRefine(c->data.observations, r, ro, boot, static_cast<std::uint64_t>(s));
        sb += b.corner_sigma_mm.mean();
        sp += r.corner_sigma_mm->mean();
        ++used;
      }
      if (used > 0)
        fmt::print("| {} | {:.3f} | {:.3f} | {:.2f} |\n", name, sb / used, sp / used, sb / sp);
    }
  }
  fmt::print("\nCPU time {:.1f} s\n", static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC);
  return 0;
}
