#include "aecal/collect/session.hpp"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "aecal/core/error.hpp"

namespace aecal::collect {

namespace {
double perObservation(double total, std::size_t n) {
  return total / static_cast<double>(std::max<std::size_t>(1, n));
}
}  // namespace

double CollectionStats::secondsPerObservation() const {
  return perObservation(search_s + approach_s, observations);
}
double CollectionStats::movesPerSearch() const { return perObservation(moves, observations); }
double CollectionStats::readsPerSearch() const { return perObservation(reads, observations); }

CollectionStats collectionStats(const std::vector<SearchCost>& costs) {
  CollectionStats s;
  s.observations = costs.size();
  for (const SearchCost& c : costs) {
    s.moves += c.moves;
    s.reads += c.reads;
    s.search_s += c.duration_s;
    s.approach_s += c.approach_s;
  }
  return s;
}

Dataset collectedDataset(const std::vector<Observation>& observations, const ProbeGeometry& probe,
                         const std::string& protocol, const std::string& strategy,
                         const std::string& journal_name) {
  JournalContents c;
  c.probe = probe;
  c.protocol.name = protocol;
  c.strategy = strategy;
  Dataset d = datasetFromJournal(c, journal_name);
  d.observations = observations;
  keepReportedPosesIfAll(d.observations);  // as datasetFromJournal's
  return d;
}

struct Session::Impl {
  std::filesystem::path path;
  SessionDevices devices;
  SessionOptions options;
  Protocol protocol;
  std::string strategy;
  ProbeGeometry probe;
  std::optional<JournalWriter> journal;     ///< none for a complete journal
  std::optional<JournalContents> complete;  ///< the journal, when it was complete
  std::unique_ptr<Collector> collector;     ///< automatic
  std::unique_ptr<ManualSession> manual;    ///< manual
  double t0 = 0;  ///< Clock time this run began [s] (construction; run() resets it)
  std::optional<SessionResult> finished;  ///< once run() or finish() returned

  Impl(std::filesystem::path p, SessionDevices d, SessionOptions o)
      : path(std::move(p)), devices(d), options(o), t0(d.clock.nowS()) {}

  /// What was recorded, from the engine's memory (never from the journal file).
  SessionResult result(CollectReport report) {
    SessionResult r;
    std::vector<Observation> observations;
    std::vector<SearchCost> costs;
    if (collector) {
      observations = collector->observations();
      costs = collector->costs();
    } else if (manual) {
      observations = manual->observations();
      costs = manual->costs();
    } else if (complete) {
      for (const JournalObservation& o : complete->observations) {
        observations.push_back(o.observation);
        costs.push_back(o.cost);
      }
    }
    r.dataset =
        collectedDataset(observations, probe, protocol.name, strategy, path.filename().string());
    r.stats = collectionStats(costs);
    r.run_s = complete ? 0.0 : devices.clock.nowS() - t0;
    report.recorded = observations.size();
    r.report = std::move(report);
    if (r.report.status == Status::Completed) {
      r.result = solveCollected(r.dataset, options.gate);
      r.marker_result = solveCollectedInMarkerFrame(r.dataset, options.gate);
    }
    return r;
  }
};

Session::Session(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Session::Session(Session&&) noexcept = default;
Session& Session::operator=(Session&&) noexcept = default;
Session::~Session() = default;

Session Session::start(const std::filesystem::path& journal, SessionDevices devices,
                       Protocol protocol, Teach teach, CollectOptions options,
                       const nlohmann::json& context, SessionOptions session) {
  auto s = std::make_unique<Impl>(journal, devices, session);
  s->protocol = protocol;
  s->strategy = options.strategy;
  s->probe = options.probe;
  s->journal.emplace(
      JournalWriter::create(journal, protocol, teach, options.probe, options.strategy, context));
  s->collector =
      std::make_unique<Collector>(devices.robot, devices.ae, devices.clock, std::move(protocol),
                                  std::move(teach), std::move(options), *s->journal,
                                  devices.tracker);
  return Session(std::move(s));
}

Session Session::startManual(const std::filesystem::path& journal, SessionDevices devices,
                             Teach teach, ManualOptions options, const nlohmann::json& context,
                             const Eigen::Isometry3d& jog_tool_T_image, SessionOptions session) {
  auto s = std::make_unique<Impl>(journal, devices, session);
  s->protocol = {"manual", "observations recorded by hand (aecal collect --manual)", {}};
  s->strategy = kManualStrategy;
  s->probe = options.probe;
  s->journal.emplace(
      JournalWriter::create(journal, s->protocol, teach, options.probe, kManualStrategy, context));
  s->manual = std::make_unique<ManualSession>(devices.robot, devices.ae, devices.clock,
                                              std::move(options), *s->journal, jog_tool_T_image);
  return Session(std::move(s));
}

Session Session::resume(const std::filesystem::path& journal, JournalContents contents,
                        SessionDevices devices, CollectOptions options,
                        const std::vector<int>& skip, ManualOptions manual,
                        const Eigen::Isometry3d& jog_tool_T_image, SessionOptions session) {
  auto s = std::make_unique<Impl>(journal, devices, session);
  s->protocol = contents.protocol;
  s->strategy = contents.strategy;
  s->probe = contents.probe;  // localise exactly as the interrupted run did
  if (contents.ended) {
    if (!skip.empty())
      throw InvalidArgument(
          fmt::format("journal {}: the protocol is already complete; there is no target to skip",
                      journal.string()));
    s->complete = std::move(contents);
    return Session(std::move(s));
  }
  for (const int k : skip)
    if (!contents.isSkipped(k)) contents.skipped.push_back(k);
  s->journal.emplace(JournalWriter::resume(journal, contents));
  for (const int k : skip) s->journal->writeSkip(k, "given up on with --skip-target", s->t0);
  if (contents.strategy == kManualStrategy) {
    manual.probe = contents.probe;
    s->manual =
        std::make_unique<ManualSession>(devices.robot, devices.ae, devices.clock, std::move(manual),
                                        *s->journal, jog_tool_T_image, &contents);
  } else {
    options.strategy = contents.strategy;
    options.applyStrategyPreset();
    options.probe = contents.probe;
    s->collector = std::make_unique<Collector>(devices.robot, devices.ae, devices.clock, contents,
                                               std::move(options), *s->journal,
                                               devices.tracker);
  }
  return Session(std::move(s));
}

bool Session::isManual() const { return impl_->manual != nullptr; }
bool Session::isComplete() const { return impl_->complete.has_value(); }
Collector* Session::collector() { return impl_->collector.get(); }
ManualSession* Session::manual() { return impl_->manual.get(); }
const std::filesystem::path& Session::journalPath() const { return impl_->path; }
const Protocol& Session::protocol() const { return impl_->protocol; }
const std::string& Session::strategy() const { return impl_->strategy; }

SessionResult Session::run(const std::atomic<bool>* stop_flag, const ProgressFn& progress) {
  Impl& s = *impl_;
  if (!s.collector || s.finished) return finish();
  s.t0 = s.devices.clock.nowS();
  CollectReport rep = s.collector->run(stop_flag, progress);
  s.journal->close();  // the engine wrote the end or the pause
  const bool completed = rep.status == Status::Completed;
  SessionResult r = s.result(std::move(rep));
  if (completed) s.finished = r;
  return r;
}

SessionResult Session::finish() {
  Impl& s = *impl_;
  if (s.finished) return *s.finished;
  if (s.collector)
    throw InvalidArgument("collect::Session::finish: an automatic session finishes with run()");
  CollectReport rep;
  rep.status = Status::Completed;
  if (s.manual) {
    s.journal->writeEnd(s.devices.clock.nowS());
    s.journal->close();
  }
  rep.total = s.complete ? s.complete->protocol.targets.size() : s.protocol.targets.size();
  s.finished = s.result(std::move(rep));
  return *s.finished;
}

SessionResult Session::pause(Status status, const std::string& message) {
  Impl& s = *impl_;
  if (!s.manual) throw InvalidArgument("collect::Session::pause: only a manual session pauses");
  s.journal->writePause(toString(status), message, s.devices.clock.nowS());
  s.journal->close();
  CollectReport rep;
  rep.status = status;
  rep.message = message;
  return s.result(std::move(rep));
}

}  // namespace aecal::collect
