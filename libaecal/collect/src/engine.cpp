// The collection engine (engine.hpp): the run's walk (origin, targets in visit order, chosen
// targets, online estimate) and its journal. The devices, the approach, the search axis, the
// learned gap and the progress line are in engine_*.hpp (docs/architecture.md).
#include "aecal/collect/engine.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "aecal/collect/tour.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/core/motion.hpp"
#include "engine_approach.hpp"
#include "engine_axis.hpp"
#include "engine_devices.hpp"
#include "engine_gap.hpp"
#include "engine_progress.hpp"
#include "engine_sensitivity.hpp"

namespace aecal::collect {

using detail::ApproachPlanner;
using detail::EngineAxis;
using detail::EngineDevices;
using detail::GapModel;
using detail::Pause;
using detail::ProgressReporter;
using detail::SensitivityControl;

struct Collector::Impl {
  Impl(Robot& r, AeSensor& a, Clock& c, Protocol p, Teach t, CollectOptions o, JournalWriter& j,
       Tracker* tr)
      : clock(c),
        tracker(tr),
        protocol(std::move(p)),
        teach(std::move(t)),
        opt(std::move(o)),
        journal(j),
        dev(r, a, opt),
        sens(a, opt.ae_sensitivity),
        approach_planner(frame, opt, teach.base_up, have_origin) {
    search = makeSearch(opt.strategy);
    fixed_targets = protocol.targets.size();
    teach_estimate = estimateFromTeach(teach);
    frame.tool_T_image = teach_estimate.tool_T_image;
    if (tracker) opt.tracker.validate();
    reporter.setTracker(tracker);
  }

  Clock& clock;
  Tracker* tracker;  ///< none: no marker recorded
  Protocol protocol;
  Teach teach;
  CollectOptions opt;
  JournalWriter& journal;
  PlanningFrame frame;
  /// The frame when the origin was aligned (the taught X, P from the origin search): the visit
  /// order's, fixed for the run and the same on resume (from the journal's teach and origin).
  PlanningFrame tour_frame;
  bool have_origin = false;
  EngineDevices dev;
  SensitivityControl sens;
  ApproachPlanner approach_planner;
  /// The shortest tour's planner, made when first needed (CollectOptions::shortest_tour).
  std::optional<VisitPlanner> visit_planner;
  GapModel gaps;
  ProgressReporter reporter;
  TaughtFrame teach_estimate;
  std::unique_ptr<MidPlaneSearch> search;
  std::vector<JournalObservation> recorded;
  std::optional<CalibrationResult> estimate;
  bool planning_from_estimate = false;  ///< `frame` is an online estimate's (updateEstimate)
  std::size_t fixed_targets = 0;  ///< targets of the protocol itself (before any were chosen)
  std::vector<int> skipped;       ///< targets given up on (the journal's "skip" lines)
  std::optional<std::size_t> current_target;  ///< the target being collected
  std::string stop_reason;                    ///< the target source's reason to finish
  /// The origin alignment, once aligned.
  std::optional<JournalObservation> origin_obs;
  /// The largest TC the last search saw (read when it found nothing) [counts].
  double failed_brightest_tc = 0;

  // ---- progress --------------------------------------------------------------------------
  void report(Phase phase, std::optional<double> tc = std::nullopt) {
    reporter.report(phase, tc, recorded.size(), plannedTotal(), clock.nowS(), estimate);
  }

  /// Targets the run will have: the protocol's, plus what the target source may still add.
  std::size_t plannedTotal() const {
    if (!opt.target_source) return protocol.targets.size();
    return std::max(protocol.targets.size(), fixed_targets + opt.target_source->budget());
  }

  // ---- targets chosen during the run ------------------------------------------------------
  /// Would the moves for `target` pass the safety checks? The same moves collectTarget() makes:
  /// the approach (ApproachPlanner::moves(): straight, or raise and descend) to the search start
  /// with the current gap, then the search's travel along +y up to its limit; and the same from the
  /// paper's gap, where collectTarget() retries when the AE was not found. Nothing is sent.
  bool feasible(const ProtocolTarget& target, const Eigen::Isometry3d& now) const {
    try {
      const Eigen::Isometry3d goal = planTargetPose(frame, target);
      const double gap = gaps.gap(target.ae_xz_mm.y(), opt, sweeps(opt.search));
      for (const double g : {gap, opt.adjust_gap_mm}) {
        const Eigen::Isometry3d start = searchStartPose(goal, frame.tool_T_image, g);
        Eigen::Isometry3d from = now;
        for (const Eigen::Isometry3d& to : approach_planner.moves(now, start)) {
          checkMove(from, to, opt.move, opt.safety);
          from = to;
        }
        const Eigen::Isometry3d end = translateImage(
            start, frame.tool_T_image, Eigen::Vector3d(0.0, opt.search.limit_mm, 0.0));
        checkMove(start, end, opt.move, opt.safety);
      }
      return true;
    } catch (const MoveRefused&) {
      return false;
    } catch (const InvalidArgument&) {
      return false;
    }
  }

  /// Asks the target source for the next target; journals and appends it. False: finished.
  bool chooseNextTarget() {
    if (!opt.target_source) return false;
    dev.checkStop();
    const Eigen::Isometry3d now = dev.pose();
    const TargetContext context{
        recorded, estimate, frame,
        opt,      now,      [this, &now](const ProtocolTarget& t) { return feasible(t, now); }};
    std::optional<ProtocolTarget> target = opt.target_source->next(context);
    if (!target) {
      stop_reason = opt.target_source->stopReason();
      return false;
    }
    if (target->label.empty())
      target->label = fmt::format("adaptive{}", protocol.targets.size() + 1);
    journal.writeTarget(protocol.targets.size(), *target, clock.nowS());
    protocol.targets.push_back(*target);
    return true;
  }

  // ---- motion ----------------------------------------------------------------------------
  /// Does the search start with a sweep on this robot?
  bool sweeps(const SearchOptions& search_options) const {
    return search->sweepsFirst(search_options, dev.robot().supportsStartMove());
  }
  /// Does the approach blend into the search after it (CollectOptions::blend_approach)? When
  /// the search starts with a sweep, which reads while the arm moves and so needs no settle.
  bool blendApproach(const SearchOptions& search_options) const {
    return opt.blend_approach && dev.robot().supportsStartMove() && sweeps(search_options);
  }

  /// Safe approach: the moves of ApproachPlanner::moves(), each checked and sent; `blend`: each
  /// started and waited for until the arm is there, without the settle (the same poses).
  void approach(const Eigen::Isometry3d& goal, bool blend) {
    const std::vector<Eigen::Isometry3d> moves = approach_planner.moves(dev.pose(), goal);
    if (moves.empty()) return;
    report(Phase::Moving);
    for (const Eigen::Isometry3d& m : moves) {
      if (blend)
        dev.moveArriving(m, clock);
      else
        dev.move(m);
    }
  }

  /// Search from where the probe is. On success the probe is on the mid-plane (stop and go), or
  /// past it with the frame to record taken on the way (a sweep).
  struct SearchResult {
    SearchOutcome outcome;
    AeReading reading;
    /// The pose to record (a sweep's frame, moved onto the fitted peak); none: the averaged
    /// pose where the probe stopped, moved onto the peak.
    std::optional<Eigen::Isometry3d> pose;
    /// A sweep's frame pose as the robot reported it, before onPeak (kept in the observation,
    /// docs/collect.md "Search while moving"); none with `pose`.
    std::optional<Eigen::Isometry3d> reported;
  };
  SearchResult searchHere(const Eigen::Isometry3d& start_cmd, double gap_mm, double depth_mm,
                          const std::string& where, const SearchOptions& search_options) {
    EngineAxis axis(dev, opt, start_cmd, frame.tool_T_image, gap_mm, depth_mm,
                    [this](double tc) { report(Phase::Searching, tc); });
    report(Phase::Searching);
    SearchOutcome out = search->search(axis, search_options);
    failed_brightest_tc = 0;
    for (const AxisSample& a : out.samples)
      failed_brightest_tc = std::max(failed_brightest_tc, a.tc);
    if (!out.found)
      throw Pause{Status::NotFound, fmt::format("{}: {}", where, out.message),
                  "adjust the AE sensitivity or the probe, then resume (the search starts "
                  "again from the planned pose)"};
    report(Phase::Recording, out.tc_best);
    if (out.record_frame >= 0) {
      const EngineAxis::Frame& f = axis.frame(out.record_frame);
      const Eigen::Isometry3d on_peak = onPeak(f.pose, out);
      return {std::move(out), f.reading, on_peak, f.pose};
    }
    std::vector<AeReading> frames = axis.readingsHere();
    for (int k = static_cast<int>(frames.size()); k < std::max(1, opt.record_reads); ++k)
      frames.push_back(dev.readValid());
    // A real frame, the one with the median DLY among those on the mid-plane.
    std::vector<AeReading> lit;
    for (const auto& f : frames)
      if (f.tc > 0) lit.push_back(f);
    if (lit.empty()) lit = frames;
    std::sort(lit.begin(), lit.end(),
              [](const AeReading& a, const AeReading& b) { return a.dly_samples < b.dly_samples; });
    return {std::move(out), lit[lit.size() / 2], std::nullopt, std::nullopt};
  }

  /// The probe pose moved along image y (with the planning X) from where the search left the
  /// AE (s_best) onto the fitted peak, when the search fitted one within max_peak_shift_mm:
  /// the arm lands within its repeatability (0.1 mm) of a command, the fit is better than that,
  /// and a shift along y changes nothing else the observation holds (x and z of the AE stay;
  /// its time of flight changes by d^2 / 2z, < 0.001 mm). See docs/collect.md.
  Eigen::Isometry3d onPeak(const Eigen::Isometry3d& pose_at_s_best,
                           const SearchOutcome& out) const {
    const double d = recordedS(out) - out.s_best_mm;
    if (d == 0.0) return pose_at_s_best;
    return translateImage(pose_at_s_best, frame.tool_T_image, Eigen::Vector3d(0.0, d, 0.0));
  }
  /// Where along the search axis the recorded pose is: the fitted peak when onPeak moves the
  /// pose there, else s_best.
  static double recordedS(const SearchOutcome& out) {
    if (!out.peak_mm || !(std::abs(*out.peak_mm - out.s_best_mm) <= kMaxPeakShiftMm))
      return out.s_best_mm;
    return *out.peak_mm;
  }
  static constexpr double kMaxPeakShiftMm = 0.3;
  /// An online estimate plans the next targets once its largest corner 1-sigma is below this
  /// [mm]: a 2.5-sigma error of the predicted AE then stays within the paper's 5 mm adjust
  /// gap, from which a search that missed is retried (docs/collect.md "The workflow").
  static constexpr double kPlanningCornerSigmaMm = 2.0;
  /// Searches repeated with another AE sensitivity before a "not found" pause (auto): from the
  /// nominal setting, 4 steps up twice reach the simulator's maximum (docs/collect.md).
  static constexpr int kSensitivityRetries = 4;

  JournalObservation makeObservation(int target, const SearchResult& sr, const std::string& label,
                                     double approach_s, double search_s) {
    JournalObservation jo;
    jo.target = target;
    Observation& ob = jo.observation;
    // The robot's report for the recorded frame is kept beside the pose moved onto the peak
    // (no data lost; docs/collect.md "Search while moving").
    ob.reported_base_T_tool = sr.reported ? *sr.reported : dev.averagedPose();
    ob.base_T_tool = sr.pose ? *sr.pose : onPeak(*ob.reported_base_T_tool, sr.outcome);
    ob.reading = sr.reading;
    ob.ae_sensitivity = sens.level();  // the search read its whole profile at this setting
    const double t_record = clock.nowS();
    if (tracker) recordAtRest(sr, ob);
    // The recording at rest finishes the search: its time counts as the search's.
    search_s += clock.nowS() - t_record;
    try {
      ob.p_image = localise(*ob.reading, opt.probe);
    } catch (const InvalidArgument& e) {
      throw Pause{Status::AeSilent, fmt::format("{}: unusable reading: {}", dev.aeName(), e.what()),
                  "check the probe settings (element count, sampling rate), then resume"};
    }
    ob.time_s = clock.nowS();
    ob.tags = {label.empty() ? fmt::format("target{}", target) : label};
    // The profile's positions are offsets from the recorded pose (docs/formats.md), so a solve
    // can tell how far each search's fitted peak is from where it recorded
    // (docs/solvers.md "Mid-plane systematic").
    const double s_recorded = recordedS(sr.outcome);
    for (const auto& s : sr.outcome.samples)
      ob.tc_profile.push_back(
          TcSample{s.s_mm - s_recorded, static_cast<int>(std::lround(s.tc))});
    jo.cost.strategy = search->name();
    jo.cost.moves = sr.outcome.moves;
    jo.cost.reads = sr.outcome.reads;
    jo.cost.duration_s = search_s;
    jo.cost.approach_s = approach_s;
    jo.cost.fitted_sigma_mm = sr.outcome.fitted_sigma_mm;
    return jo;
  }

  /// With a tracker (docs/collect.md "Tracked marker"): the observation is recorded at rest,
  /// so its tooltip pose, AE frame and marker pose belong to one still pose of the arm. When
  /// the pose the search records is not where the arm stands (a sweep's frame, or the fitted
  /// peak up to kMaxPeakShiftMm along y), the arm moves there first (along the search axis just
  /// travelled) and the pose and the AE are read again there (the median-DLY lit frame of at
  /// least three; the search's frame if none is lit). Then the tracker's window.
  void recordAtRest(const SearchResult& sr, Observation& ob) {
    if (sr.pose || recordedS(sr.outcome) != sr.outcome.s_best_mm) {
      dev.move(ob.base_T_tool);
      ob.base_T_tool = dev.averagedPose();
      ob.reported_base_T_tool = ob.base_T_tool;  // recorded at rest where the arm reports it
      std::vector<AeReading> lit;
      for (int k = 0; k < std::max(3, opt.record_reads); ++k)
        if (const AeReading r = dev.readValid(); r.tc > 0) lit.push_back(r);
      std::sort(lit.begin(), lit.end(), [](const AeReading& a, const AeReading& b) {
        return a.dly_samples < b.dly_samples;
      });
      if (!lit.empty()) ob.reading = lit[lit.size() / 2];
    }
    dev.checkStop();
    StillPoseRecord rec;
    try {
      rec = recordStillPose(*tracker, opt.tracker);
    } catch (const Error& e) {
      throw Pause{Status::TrackerLost,
                  fmt::format("{}: no pose of tool '{}': {}", tracker->name(),
                              tracker->toolName(), e.what()),
                  "bring the marker back into the tracker's view (nothing between the camera "
                  "and the marker, the marker facing the camera), check that the tracker "
                  "streams the tool (PlusServer running, its device name), then resume"};
    }
    if (!rec.still)
      throw Pause{
          Status::TrackerUnsteady,
          fmt::format("{}: tool '{}' did not hold still while the arm did: {} windows of {} "
                      "poses, the last spread {:.3f} mm / {:.3f} deg RMS (still: at most {:g} mm "
                      "/ {:g} deg)",
                      tracker->name(), tracker->toolName(), rec.windows, opt.tracker.samples,
                      rec.pose.rms_mm, rec.pose.rms_deg, opt.tracker.still_rms_mm,
                      opt.tracker.still_rms_deg),
          "check that the marker is rigid on the probe and the tracker on a steady stand, "
          "and that nothing vibrates the arm, then resume"};
    ob.tracker_T_marker = rec.pose.mean;
  }

  void setOriginFrame(const JournalObservation& origin) {
    frame.base_T_tool_origin = origin.observation.base_T_tool;
    frame.P_base = frame.base_T_tool_origin * (frame.tool_T_image * origin.observation.p_image);
    have_origin = true;
    origin_obs = origin;
    tour_frame = frame;
    visit_planner.reset();
  }

  /// What the recorded searches say about the AE sensitivity (sensitivity.hpp).
  std::vector<SensitivitySample> sensitivitySamples() const {
    return sensitivityHistory(origin_obs, recorded, protocol);
  }

  void alignOrigin() {
    const double t0 = clock.nowS();
    reporter.setTarget(0, "origin");
    const bool blend = blendApproach(opt.search);
    approach(teach.base_T_tool_O, blend);
    const double t1 = clock.nowS();
    // The user taught O with the AE ahead along +y at an unknown distance: no gap, and the
    // expected depth is unknown (20 mm is the middle of the image).
    sens.beforeSearch(0.0, sensitivitySamples());
    SearchResult sr;
    double t_search = t1;
    try {
      sr = searchHere(teach.base_T_tool_O, 0.0, 20.0, "origin search at O", opt.search);
    } catch (const Pause& p) {
      // TC 0 or too dim (or too bright) for a peak: another sensitivity, and search again from
      // O (auto only; a few times at most).
      Pause last = p;
      for (int retry = 0;; ++retry) {
        if (last.status != Status::NotFound || retry == kSensitivityRetries ||
            !sens.adjustAfterFailure(failed_brightest_tc))
          throw last;
        approach(teach.base_T_tool_O, blend);
        t_search = clock.nowS();
        try {
          sr = searchHere(teach.base_T_tool_O, 0.0, 20.0, "origin search at O", opt.search);
          break;
        } catch (const Pause& q) {
          last = q;
        }
      }
    }
    JournalObservation jo =
        makeObservation(-1, sr, "origin", t_search - t0, clock.nowS() - t_search);
    journal.writeOrigin(jo);
    setOriginFrame(jo);
  }

  /// Recorded or given up on?
  bool targetDone(std::size_t k) const {
    if (std::find(skipped.begin(), skipped.end(), static_cast<int>(k)) != skipped.end())
      return true;
    for (const auto& r : recorded)
      if (r.target == static_cast<int>(k)) return true;
    return false;
  }

  /// The target run() collects next, none when all are done (docs/collect.md "Visit order"):
  /// of the protocol's own (the first fixed_targets) those not recorded nor skipped, in protocol
  /// order, or with reorder_targets the first of the shortest tour over them in planned time
  /// from the last one recorded (the origin before any), or with shortest_tour off the first in
  /// the nearest-orientation order from the origin; then the chosen ones in the order they were
  /// chosen. A function of the journal's state only (protocol, teach, origin, what is recorded
  /// and skipped), so a resumed run goes on as the uninterrupted one would have.
  std::optional<std::size_t> nextTarget() {
    std::vector<std::size_t> left;
    for (std::size_t k = 0; k < fixed_targets; ++k)
      if (!targetDone(k)) left.push_back(k);
    if (left.empty()) {
      for (std::size_t k = fixed_targets; k < protocol.targets.size(); ++k)
        if (!targetDone(k)) return k;
      return std::nullopt;
    }
    if (!opt.reorder_targets) return left.front();
    if (!opt.shortest_tour) {
      for (const std::size_t k : protocolVisitOrder(protocol, fixed_targets, true))
        if (!targetDone(k)) return k;
    }
    if (!visit_planner)
      visit_planner.emplace(tour_frame, protocol, fixed_targets, opt, teach.base_up,
                            blendApproach(opt.search));
    std::size_t from = visit_planner->originNode();
    if (!recorded.empty() && recorded.back().target >= 0 &&
        static_cast<std::size_t>(recorded.back().target) < fixed_targets)
      from = static_cast<std::size_t>(recorded.back().target);
    return visit_planner->tour(from, left).front();
  }

  void collectTarget(std::size_t k) {
    current_target = k;
    const ProtocolTarget& target = protocol.targets[k];
    reporter.setTarget(recorded.size() + 1, target.label);
    const double t0 = clock.nowS();
    const double depth = target.ae_xz_mm.y();
    double gap = gaps.gap(depth, opt, sweeps(opt.search));
    SearchOptions search_options = opt.search;
    search_options.fast_sigma_hint_mm = gaps.sigmaHint(depth);
    search_options.expected_peak_mm = gap;
    const Eigen::Isometry3d goal = planTargetPose(frame, target);
    const std::string where =
        fmt::format("target {} of {} ({})", k + 1, protocol.targets.size(), target.label);
    sens.beforeSearch(targetTiltDeg(target), sensitivitySamples());
    const bool blend = blendApproach(search_options);
    approach(searchStartPose(goal, frame.tool_T_image, gap), blend);
    double t1 = clock.nowS();
    SearchResult sr;
    try {
      sr = searchHere(searchStartPose(goal, frame.tool_T_image, gap), gap, depth, where,
                      search_options);
    } catch (const Pause& p) {
      // A learned gap smaller than the paper's may have put the AE behind the search path, and
      // at a large angle the AE may be below the board's threshold (TC 0 throughout, or a dim
      // profile the cut-off truncates): retry from the paper's gap with the sensitivity
      // adjusted (auto), again while it helps (a few times at most), before asking the user.
      Pause last = p;
      for (int retry = 0;; ++retry) {
        if (last.status != Status::NotFound || retry == kSensitivityRetries) throw last;
        const bool gap_retry = gap < opt.adjust_gap_mm;
        const bool adjusted = sens.adjustAfterFailure(failed_brightest_tc);
        if (!gap_retry && !adjusted) throw last;
        gap = opt.adjust_gap_mm;
        search_options.expected_peak_mm = gap;
        approach(searchStartPose(goal, frame.tool_T_image, gap), blend);
        t1 = clock.nowS();
        try {
          sr = searchHere(searchStartPose(goal, frame.tool_T_image, gap), gap, depth, where,
                          search_options);
          break;
        } catch (const Pause& q) {
          last = q;
        }
      }
    }
    JournalObservation jo =
        makeObservation(static_cast<int>(k), sr, target.label, t1 - t0, clock.nowS() - t1);
    jo.cost.gap_mm = gap;
    jo.cost.estimate_used = planning_from_estimate;
    journal.writeObservation(jo);
    recorded.push_back(std::move(jo));
    gaps.learn(depth, std::abs(sr.outcome.peak_mm.value_or(sr.outcome.s_best_mm) - gap),
               sr.outcome.fitted_sigma_mm);
    current_target.reset();
    report(Phase::Recording, sr.outcome.tc_best);
    updateEstimate();
  }

  void updateEstimate() {
    if (!opt.online_estimate || recorded.size() < opt.online_min_observations) return;
    report(Phase::Estimating);
    std::vector<Observation> obs;
    for (const auto& r : recorded) obs.push_back(r.observation);
    std::optional<CalibrationResult> e = estimateCalibration(obs, opt.probe);
    if (!e) return;
    // Trust it only if it explains the data (a few mm at worst).
    const double worst = e->residuals_mm.empty()
                             ? 0.0
                             : *std::max_element(e->residuals_mm.begin(), e->residuals_mm.end());
    if (!(worst < 3.0)) return;
    estimate = std::move(e);
    // Plan with it only if it is also sure of itself: a few observations from similar poses
    // can be explained by an X that is not determined (seen on the simulator: 5 observations,
    // residuals under 0.1 mm, a largest corner 1-sigma of 16 mm, X 11 mm and 34 deg from the
    // teach's; the next target's AE then lay 15 mm off in the image and was never lit).
    if (!estimate->corner_sigma_mm ||
        estimate->corner_sigma_mm->maxCoeff() < kPlanningCornerSigmaMm) {
      frame.tool_T_image = estimate->tool_T_image;
      frame.P_base = estimate->P_base;
      planning_from_estimate = true;
    }
    journal.writeEstimate(recorded.size(), estimate->tool_T_image, estimate->corner_sigma_mm,
                          clock.nowS());
    report(Phase::Estimating);  // show the new sigma now, not one observation late
  }
};

Collector::Collector(Robot& robot, AeSensor& ae, Clock& clock, Protocol protocol, Teach teach,
                     CollectOptions options, JournalWriter& journal, Tracker* tracker)
    : impl_(std::make_unique<Impl>(robot, ae, clock, std::move(protocol), std::move(teach),
                                   std::move(options), journal, tracker)) {}

Collector::Collector(Robot& robot, AeSensor& ae, Clock& clock, const JournalContents& contents,
                     CollectOptions options, JournalWriter& journal, Tracker* tracker)
    : impl_(std::make_unique<Impl>(robot, ae, clock, contents.protocol, contents.teach,
                                   std::move(options), journal, tracker)) {
  Impl& s = *impl_;
  s.recorded = contents.observations;
  s.skipped = contents.skipped;
  // The header's protocol is the fixed part; targets chosen during the run follow it.
  if (contents.header.contains("protocol"))
    s.fixed_targets =
        std::min(s.protocol.targets.size(), contents.header.at("protocol").at("targets").size());
  if (contents.origin) s.setOriginFrame(*contents.origin);
  s.updateEstimate();
}

Collector::~Collector() = default;

CollectReport Collector::run(const std::atomic<bool>* stop_flag, const ProgressFn& progress) {
  Impl& s = *impl_;
  s.dev.setStopFlag(stop_flag);
  s.reporter.begin(&progress, s.clock.nowS(), s.recorded.size());
  CollectReport rep;
  rep.total = s.protocol.targets.size();
  try {
    s.sens.begin();
    if (!s.have_origin) s.alignOrigin();
    while (const std::optional<std::size_t> k = s.nextTarget()) s.collectTarget(*k);
    while (s.chooseNextTarget()) s.collectTarget(s.protocol.targets.size() - 1);
    s.journal.writeEnd(s.clock.nowS());
    rep.status = Status::Completed;
    rep.message =
        fmt::format("recorded {} of {} observations", s.recorded.size(), s.protocol.targets.size());
    if (!s.stop_reason.empty()) rep.message += " (" + s.stop_reason + ")";
    if (!s.skipped.empty()) rep.message += fmt::format(" ({} skipped)", s.skipped.size());
  } catch (const Pause& p) {
    s.dev.stop();
    rep.status = p.status;
    rep.message = p.message;
    rep.what_to_do = p.what_to_do;
    s.journal.writePause(toString(p.status), p.message, s.clock.nowS());
    if (p.status == Status::Interrupted) s.journal.close();
  }
  rep.recorded = s.recorded.size();
  rep.total = s.protocol.targets.size();
  rep.estimate = s.estimate;
  rep.stop_reason = s.stop_reason;
  rep.paused_target = rep.status == Status::Completed ? std::nullopt : s.current_target;
  rep.skipped = s.skipped.size();
  s.reporter.end();
  s.dev.setStopFlag(nullptr);
  return rep;
}

std::vector<Observation> Collector::observations() const {
  std::vector<Observation> v;
  for (const auto& r : impl_->recorded) v.push_back(r.observation);
  return v;
}

std::vector<SearchCost> Collector::costs() const {
  std::vector<SearchCost> v;
  for (const auto& r : impl_->recorded) v.push_back(r.cost);
  return v;
}

Eigen::Isometry3d Collector::planningToolTImage() const { return impl_->frame.tool_T_image; }
const TaughtFrame& Collector::teachEstimate() const { return impl_->teach_estimate; }
std::optional<CalibrationResult> Collector::onlineEstimate() const { return impl_->estimate; }
const GuardedRobot& Collector::guardedRobot() const { return impl_->dev.robot(); }

}  // namespace aecal::collect
