#pragma once
/// \file
/// The AE's directivity as a searched collection shows it (docs/solvers.md "Directivity
/// correction"): an AE less sensitive to sound arriving off its axis puts the TC peak of a
/// tilted probe off the geometric mid-plane, by an amount the TC profiles themselves predict.
/// The solve corrects its data with it (aecal::solve's calibrate()) and a check its own with
/// the model the calibration stored (aecal::collect's testObservations(), updateCalibration());
/// here so that both use one model.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "aecal/core/dataset.hpp"

namespace aecal {

/// The paper's AE directivity: its ~40 deg cut-off and the sensitivity just inside it
/// (docs/simulator.md, `ae.directivity_at_cutoff`). The mid-plane systematic assumes it where
/// the data are not corrected; the correction floors S at the latter.
constexpr double kDirectivityCutoffRad = 40.0 * 3.14159265358979323846 / 180.0;
constexpr double kDirectivityAtCutoff = 0.3;
/// The curvature a of S = 1 - a theta^2 of that directivity [1/rad^2] (1.436).
constexpr double kPaperDirectivityA =
    (1.0 - kDirectivityAtCutoff) / (kDirectivityCutoffRad * kDirectivityCutoffRad);

/// Peak of a TC profile: weighted least squares of log TC = a + b s + c s^2 over the samples
/// with TC >= kProfileFloorTc (weight TC, the inverse variance of log TC under counting noise).
/// Below the floor the board's threshold censors the counts (the fast search's
/// fast_fit_floor_tc, docs/collect.md).
struct TcProfilePeak {
  double mu_mm = 0;     ///< peak position, in the profile's positions [mm]
  double sigma_mm = 0;  ///< Gaussian width [mm]
  double tc = 0;        ///< peak TC [counts]
};
constexpr double kProfileFloorTc = 10.0;
/// nullopt: fewer than 3 distinct positions at or above the floor and below the counter's
/// ceiling (counterCeilingTc: those are left out too), or no peak (c >= 0).
std::optional<TcProfilePeak> fitTcProfile(const std::vector<TcSample>& profile);

/// The TC at which the board's counter saturated in these readings: their largest value when
/// at least 3 of them read exactly it (a counter at its ceiling reads one value again and
/// again; counting noise spreads a peak of 100 counts over +-10), else +infinity. Readings at
/// the ceiling say only that the true TC is above it: the peak fits leave them out, and the
/// flanks below it still place the peak (a frame's information on the peak is largest 1.4
/// beam widths out and vanishes at the top).
double counterCeilingTc(const std::vector<double>& tcs);

/// Per observation, its profile's peak against the recorded pose, which is where the profile's
/// positions are measured from (docs/formats.md). A fit more than 2 sigma from the recorded
/// pose is not this search's peak (a second lobe, too few samples on one flank) and is left
/// out, as are observations without a profile.
std::vector<std::optional<TcProfilePeak>> usableProfilePeaks(const std::vector<Observation>& obs);

/// Peak TCs compare only at one board setting: the gain per setting is the board's own and
/// not known here (docs/solvers.md "Directivity correction"). True where observation i's
/// profile is usable and was read at the setting (Observation::ae_sensitivity, none counting as
/// one setting) of most usable profiles; ties go to the setting seen first.
std::vector<bool> atCommonSensitivity(const std::vector<Observation>& obs,
                                      const std::vector<std::optional<TcProfilePeak>>& peaks);

/// The AE's sensitivity S(theta) = 1 - a theta^2 about its axis (the lowest even term of a
/// smooth directivity), theta the beam's tilt from the image orientation `base_R_axis_image`,
/// whose beam (image z) points along the axis (tilts as imageRotationFrom, observability.hpp).
struct DirectivityModel {
  double a = 0, a_sigma = 0;  ///< the curvature [1/rad^2] and its standard error
  int profiles = 0;           ///< peak TCs it was fitted to (0: assumed, not fitted)
  Eigen::Matrix3d base_R_axis_image = Eigen::Matrix3d::Identity();
};
/// Fewer profiles than this fit the four coefficients too loosely for the correction to pay:
/// measured on the simulator (docs/solvers.md "Directivity correction"), 8 made X worse and
/// with 11 the covariance fell further than the error did; the quick protocol's 14 halve
/// its corner error at a coverage ratio of 1.05.
constexpr int kDirectivityMinProfiles = 14;

/// a and the axis fitted to the usable profiles' peak TCs read at the common board setting
/// (atCommonSensitivity), peak = c (1 - a |theta - theta0|^2)
/// by least squares (linear in 1, theta_x, theta_y, theta^2 with theta the tilt from the
/// collection's mean image orientation; theta0 the axis's tilt from it), a's standard error
/// by the delta method. nullopt with fewer than kDirectivityMinProfiles usable profiles, a
/// spread of theta^2 under (5 deg)^2, a design that does not determine the four
/// coefficients, no peak, or an a not above twice its standard error (no directivity the data
/// can show).
/// `tool_R_image`: the rotation of the current estimate of X.
std::optional<DirectivityModel> estimateDirectivity(const std::vector<Observation>& obs,
                                                    const Eigen::Matrix3d& tool_R_image);

/// Where the model puts each observation's AE off the image plane at its recorded pose: a
/// profile of width sigma_b (its fit) at depth z, tilted by theta_x about image x, peaks
/// sigma_b^2 d ln S / dy off the geometric mid-plane, so the AE is at
///     y = 2 a sigma_b^2 theta_x / (z S(theta)),   S floored at kDirectivityAtCutoff,
/// in the image. 0 for an observation without a usable profile.
struct DirectivityCorrection {
  DirectivityModel model;
  std::vector<double> y_mm;  ///< per observation [mm]
  double largest_mm = 0;     ///< the largest |y_mm|
  std::string text;          ///< one clause for a summary
};
DirectivityCorrection directivityShifts(const DirectivityModel& model,
                                        const std::vector<Observation>& obs,
                                        const Eigen::Matrix3d& tool_R_image);

/// Shifts under this everywhere change nothing the data can show: estimateDirectivityCorrection
/// leaves such data as recorded.
constexpr double kDirectivityMinShiftMm = 1e-3;

/// estimateDirectivity, then directivityShifts on the same observations; nullopt where the
/// first is, or where every shift is under kDirectivityMinShiftMm.
std::optional<DirectivityCorrection> estimateDirectivityCorrection(
    const std::vector<Observation>& obs, const Eigen::Matrix3d& tool_R_image);

/// `obs` with p_image.y set to the correction's y_mm (same order and size).
std::vector<Observation> withDirectivityCorrection(std::vector<Observation> obs,
                                                   const DirectivityCorrection& correction);

}  // namespace aecal
