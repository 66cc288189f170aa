#include "aecal/collect/journal.hpp"

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "aecal/core/bounds.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/input_file.hpp"
#include "aecal/core/json_text.hpp"
#include "aecal/core/tag.hpp"
#include "aecal/io/codecs.hpp"
#include "aecal/io/protocol_io.hpp"
#include "aecal/io/teach_io.hpp"

namespace aecal::collect {
namespace {

using nlohmann::json;

json vecToJson(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

/// An integer from a journal line: nlohmann's get<int>() on a float or a huge integer is
/// undefined behaviour (found by fuzz_journal_parser), so the type and range are checked first.
int toInt(const json& v) {
  if (!v.is_number_integer() || v.get<std::int64_t>() < std::numeric_limits<int>::min() ||
      v.get<std::int64_t>() > std::numeric_limits<int>::max())
    throw InvalidArgument(fmt::format("expected an integer, found {}",
                                      v.is_number() ? v.dump() : std::string(v.type_name())));
  return static_cast<int>(v.get<std::int64_t>());
}

std::size_t toIndex(const json& v) {
  if (!v.is_number_unsigned())
    throw InvalidArgument(fmt::format("expected a non-negative integer, found {}",
                                      v.is_number() ? v.dump() : std::string(v.type_name())));
  return v.get<std::size_t>();
}

template <int N>
Eigen::Matrix<double, N, 1> vecFromJson(const json& j, const std::string& what) {
  if (!j.is_array() || j.size() != static_cast<std::size_t>(N))
    throw InvalidArgument(fmt::format("{}: expected an array of {} numbers", what, N));
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    if (!j[static_cast<std::size_t>(i)].is_number())
      throw InvalidArgument(fmt::format("{}[{}]: expected a number", what, i));
    v[i] = j[static_cast<std::size_t>(i)].get<double>();
  }
  return v;
}

json readingToJson(const AeReading& r) {
  return {{"ntotal", r.ntotal},
          {"dly_samples", r.dly_samples},
          {"es", r.es},
          {"tc", r.tc},
          {"t_s", r.t_s}};
}

AeReading readingFromJson(const json& j) {
  AeReading r;
  r.ntotal = toInt(j.at("ntotal"));
  r.dly_samples = j.at("dly_samples").get<double>();
  r.es = toInt(j.at("es"));
  r.tc = toInt(j.at("tc"));
  r.t_s = j.at("t_s").get<double>();
  // The readers' ranges (aecal/core/bounds.hpp): a journal is a data set in the making.
  for (const std::string& p :
       {bounds::ntotalProblem(r.ntotal), bounds::esProblem(r.es, r.ntotal), bounds::tcProblem(r.tc),
        bounds::delayProblem(r.dly_samples), bounds::timeProblem(r.t_s)})
    if (!p.empty()) throw InvalidArgument("reading: " + p);
  return r;
}

/// An io codec's result at a journal field (aecal/io/codecs.hpp: one codec per type, in the
/// journal's layout): its ParseError, which names the field, becomes the line's error below.
template <class F>
auto fromIo(F&& decode) {
  try {
    return decode();
  } catch (const ParseError& e) {
    throw InvalidArgument(e.what());
  }
}

/// The observation's optional poses beside base_T_tool, each in the journal's pose layout when
/// recorded (as the data set's pose groups, docs/formats.md "Tracker poses", "Reported poses").
struct OptionalPose {
  const char* key;
  std::optional<Eigen::Isometry3d> Observation::*pose;
};
constexpr OptionalPose kOptionalPoses[] = {
    // The tracked marker's pose (docs/collect.md "Tracked marker").
    {"tracker_T_marker", &Observation::tracker_T_marker},
    // The robot's report before the move onto the fitted peak (docs/collect.md "Search while
    // moving").
    {"reported_base_T_tool", &Observation::reported_base_T_tool},
};

json observationToJson(const JournalObservation& o, const char* type) {
  const Observation& ob = o.observation;
  json profile = json::array();
  for (const auto& s : ob.tc_profile) profile.push_back({s.y_mm, s.tc});
  json j = {{"type", type},
            {"target", o.target},
            {"base_T_tool", io::poseToJson(ob.base_T_tool, io::Layout::Journal)},
            {"p_image", vecToJson(ob.p_image)},
            {"time_s", ob.time_s},
            {"tags", ob.tags},
            {"tc_profile", profile},
            {"search",
             {{"strategy", o.cost.strategy},
              {"moves", o.cost.moves},
              {"reads", o.cost.reads},
              {"duration_s", o.cost.duration_s},
              {"approach_s", o.cost.approach_s},
              {"fitted_sigma_mm", o.cost.fitted_sigma_mm},
              {"gap_mm", o.cost.gap_mm},
              {"estimate_used", o.cost.estimate_used}}}};
  if (ob.reading) j["reading"] = readingToJson(*ob.reading);
  if (ob.ae_sensitivity) j["ae_sensitivity"] = *ob.ae_sensitivity;
  for (const OptionalPose& p : kOptionalPoses)
    if (ob.*p.pose) j[p.key] = io::poseToJson(*(ob.*p.pose), io::Layout::Journal);
  return j;
}

JournalObservation observationFromJson(const json& j) {
  JournalObservation o;
  o.target = toInt(j.at("target"));
  Observation& ob = o.observation;
  ob.base_T_tool = poseFromJson(j.at("base_T_tool"), "base_T_tool");
  ob.p_image = vecFromJson<3>(j.at("p_image"), "p_image");
  ob.time_s = j.at("time_s").get<double>();
  if (const std::string p = bounds::timeProblem(ob.time_s); !p.empty())
    throw InvalidArgument("time_s: " + p);
  for (int k = 0; k < 3; ++k) {
    if (const std::string p = bounds::lengthProblem(ob.p_image(k)); !p.empty())
      throw InvalidArgument("p_image: " + p);
    if (const std::string p = bounds::lengthProblem(ob.base_T_tool.translation()(k)); !p.empty())
      throw InvalidArgument("base_T_tool translation: " + p);
  }
  ob.tags = j.at("tags").get<std::vector<std::string>>();
  for (const auto& s : j.at("tc_profile"))
    ob.tc_profile.push_back(TcSample{s.at(0).get<double>(), toInt(s.at(1))});
  if (j.contains("reading")) ob.reading = readingFromJson(j.at("reading"));
  if (j.contains("ae_sensitivity")) {
    const json& v = j.at("ae_sensitivity");
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw InvalidArgument("ae_sensitivity: must be a finite number (the AE board's setting)");
    ob.ae_sensitivity = v.get<double>();
  }
  for (const OptionalPose& p : kOptionalPoses) {  // absent in journals written before them
    if (!j.contains(p.key)) continue;
    const Eigen::Isometry3d T = poseFromJson(j.at(p.key), p.key);
    for (int k = 0; k < 3; ++k)
      if (const std::string why = bounds::lengthProblem(T.translation()(k)); !why.empty())
        throw InvalidArgument(std::string(p.key) + " translation: " + why);
    ob.*p.pose = T;
  }
  const json& c = j.at("search");
  o.cost.strategy = c.at("strategy").get<std::string>();
  o.cost.moves = toInt(c.at("moves"));
  o.cost.reads = toInt(c.at("reads"));
  o.cost.duration_s = c.at("duration_s").get<double>();
  o.cost.approach_s = c.at("approach_s").get<double>();
  o.cost.fitted_sigma_mm = c.value("fitted_sigma_mm", 0.0);
  o.cost.gap_mm = c.value("gap_mm", 0.0);
  o.cost.estimate_used = c.value("estimate_used", false);
  return o;
}

/// The header's context, as aecal collect writes it (aecal/bench/world.hpp): each key it reads
/// back on --resume has the type it was written with, so a resume never meets a JSON type
/// error later.
void checkContext(const json& context) {
  const auto need = [&](const char* key, bool ok, const char* what) {
    if (context.contains(key) && !ok)
      throw InvalidArgument(fmt::format("the header's context.{} is {}, not {}", key,
                                        context.at(key).type_name(), what));
  };
  const auto is = [&](const char* key, json::value_t t) {
    return context.contains(key) && context.at(key).type() == t;
  };
  for (const char* key : {"world", "robot", "ae", "tracker", "tracker_tool"})
    need(key, is(key, json::value_t::string), "a string");
  for (const char* key : {"rtde_port", "secondary_port", "dashboard_port", "baud"})
    need(key, context.contains(key) && context.at(key).is_number_integer(), "an integer");
  need("sim_config", is("sim_config", json::value_t::object), "an object");
  need("adaptive", is("adaptive", json::value_t::object), "an object");
  if (context.contains("adaptive")) {
    const json& a = context.at("adaptive");
    if (a.contains("target_corner_sigma_mm") && !a.at("target_corner_sigma_mm").is_number())
      throw InvalidArgument("the header's context.adaptive.target_corner_sigma_mm is not a number");
    if (a.contains("budget") && !a.at("budget").is_number_unsigned())
      throw InvalidArgument("the header's context.adaptive.budget is not a non-negative integer");
  }
}

/// A protocol label becomes the observation's tag; refuse one the data set could not hold
/// before anything is recorded (not at the end of the run, when every resume would fail).
void checkLabel(const std::string& label, const std::string& where) {
  if (label.empty()) return;
  if (const std::string why = tagProblem(label); !why.empty())
    throw InvalidArgument(fmt::format("{} label: {}", where, why));
}

/// Creates `path` holding `first_line`, or fails if it exists: the line goes to a new temporary
/// file in the same directory (mkstemp), is fsynced, and the file is then given its name with
/// renameat2(RENAME_NOREPLACE), or link(2) where that is not supported: neither replaces an
/// existing file. A run killed at any instant leaves no journal or one with its header, never
/// an empty one (at worst a stray `<name>.tmp-XXXXXX`). Returns a descriptor open for appending.
int createWithFirstLine(const std::filesystem::path& path, const std::string& first_line) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  std::string tmp = (dir / (path.filename().string() + ".tmp-XXXXXX")).string();
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) {
    const int err = errno;
    throw IoError(fmt::format("cannot create journal '{}': cannot create a file in '{}': {}",
                              path.string(), dir.string(), std::strerror(err)));
  }
  auto fail = [&](const std::string& what, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw IoError(fmt::format("cannot create journal '{}': {}: {}{}", path.string(), what,
                              std::strerror(err),
                              err == EEXIST ? " (a previous run's journal: continue it with "
                                              "--resume, or choose another --journal file)"
                                            : ""));
  };
  const mode_t mask = ::umask(0);
  ::umask(mask);
  (void)::fchmod(fd, 0644 & ~mask);
  (void)::fcntl(fd, F_SETFD, FD_CLOEXEC);
  std::size_t done = 0;
  while (done < first_line.size()) {
    const ssize_t n = ::write(fd, first_line.data() + done, first_line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail("write", errno);
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) fail("fsync", errno);
  if (::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, path.c_str(), RENAME_NOREPLACE) != 0) {
    const int err = errno;
    if (err != EINVAL && err != ENOSYS && err != ENOTSUP) fail("rename", err);
    if (::link(tmp.c_str(), path.c_str()) != 0) fail("link", errno);
    ::unlink(tmp.c_str());
  }
  if (::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_APPEND) != 0) fail("fcntl", errno);
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);  // the new name is durable too
    ::close(dfd);
  }
  return fd;
}

int openOrThrow(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    throw IoError(fmt::format("cannot open journal '{}': {}{}", path.string(), std::strerror(err),
                              err == EEXIST ? " (a previous run's journal: continue it with "
                                              "--resume, or choose another --journal file)"
                                            : ""));
  }
  return fd;
}

}  // namespace

json poseToJson(const Eigen::Isometry3d& T) { return io::poseToJson(T, io::Layout::Journal); }

Eigen::Isometry3d poseFromJson(const json& j, const std::string& what) {
  return fromIo([&] { return io::poseFromJson(j, what, io::Layout::Journal); });
}

bool JournalContents::isSkipped(int k) const {
  return std::find(skipped.begin(), skipped.end(), k) != skipped.end();
}

bool JournalContents::hasTarget(int k) const {
  for (const auto& o : observations)
    if (o.target == k) return true;
  return false;
}

JournalWriter JournalWriter::create(const std::filesystem::path& path, const Protocol& protocol,
                                    const Teach& teach, const ProbeGeometry& probe,
                                    const std::string& strategy, const json& context) {
  for (std::size_t k = 0; k < protocol.targets.size(); ++k)
    checkLabel(protocol.targets[k].label, fmt::format("protocol target {}", k + 1));
  if (!context.is_object() && !context.is_null())
    throw InvalidArgument("journal context must be a JSON object");
  const json header = {{"type", "header"},
                       {"format", "aecal-journal"},
                       {"version", kJournalVersion},
                       {"protocol", io::protocolToJson(protocol, io::Layout::Journal)},
                       {"teach", io::teachToJson(teach, io::Layout::Journal)},
                       {"probe", io::probeToJson(probe)},
                       {"strategy", strategy},
                       {"context", context.is_null() ? json::object() : context}};
  return JournalWriter(path, createWithFirstLine(path, header.dump() + "\n"));
}

JournalWriter JournalWriter::resume(const std::filesystem::path& path,
                                    const JournalContents& contents) {
  const int fd = openOrThrow(path, O_WRONLY | O_APPEND);
  // Cut a torn last line so the next record starts on a line of its own.
  if (::ftruncate(fd, static_cast<off_t>(contents.valid_bytes)) != 0) {
    const int err = errno;
    ::close(fd);
    throw IoError(fmt::format("cannot truncate the torn last line of journal '{}': {}",
                              path.string(), std::strerror(err)));
  }
  return JournalWriter(path, fd);
}

JournalWriter::JournalWriter(JournalWriter&& other) noexcept
    : path_(std::move(other.path_)), fd_(other.fd_) {
  other.fd_ = -1;
}

JournalWriter& JournalWriter::operator=(JournalWriter&& other) noexcept {
  if (this != &other) {
    close();
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

JournalWriter::~JournalWriter() { close(); }

void JournalWriter::close() noexcept {
  if (fd_ >= 0) {
    ::fsync(fd_);
    ::close(fd_);
    fd_ = -1;
  }
}

void JournalWriter::writeLine(const json& line) {
  if (fd_ < 0) throw IoError(fmt::format("journal '{}' is closed; cannot append", path_.string()));
  const std::string text = line.dump() + "\n";
  // One write(2) per line (O_APPEND): a crash leaves at most a torn last line, never a gap.
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError(fmt::format("cannot write journal '{}': {} (is the disk full?)", path_.string(),
                                std::strerror(errno)));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd_) != 0)
    throw IoError(
        fmt::format("cannot fsync journal '{}': {}", path_.string(), std::strerror(errno)));
}

void JournalWriter::writeOrigin(const JournalObservation& origin) {
  writeLine(observationToJson(origin, "origin"));
}

void JournalWriter::writeObservation(const JournalObservation& observation) {
  writeLine(observationToJson(observation, "observation"));
}

void JournalWriter::writeEstimate(std::size_t n, const Eigen::Isometry3d& tool_T_image,
                                  const std::optional<Eigen::Vector4d>& corner_sigma_mm,
                                  double time_s) {
  json j = {{"type", "estimate"},
            {"observations", n},
            {"tool_T_image", io::poseToJson(tool_T_image, io::Layout::Journal)},
            {"time_s", time_s}};
  if (corner_sigma_mm) j["corner_sigma_mm"] = vecToJson(*corner_sigma_mm);
  writeLine(j);
}

void JournalWriter::writePause(const std::string& status, const std::string& message,
                               double time_s) {
  writeLine({{"type", "pause"}, {"status", status}, {"message", message}, {"time_s", time_s}});
}

void JournalWriter::writeTarget(std::size_t index, const ProtocolTarget& target, double time_s) {
  checkLabel(target.label, fmt::format("target {}", index + 1));
  json line = io::protocolTargetToJson(target, io::Layout::Journal);
  line["type"] = "target";
  line["index"] = index;
  line["time_s"] = time_s;
  writeLine(line);
}

void JournalWriter::writeUndo(int target, double time_s) {
  writeLine({{"type", "undo"}, {"target", target}, {"time_s", time_s}});
}

void JournalWriter::writeSkip(int target, const std::string& reason, double time_s) {
  writeLine({{"type", "skip"}, {"target", target}, {"reason", reason}, {"time_s", time_s}});
}

void JournalWriter::writeEnd(double time_s) { writeLine({{"type", "end"}, {"time_s", time_s}}); }

JournalContents readJournal(const std::filesystem::path& path) {
  return parseJournal(readInputFile(path, "journal"), path.string());  // core/input_file.hpp
}

JournalContents parseJournal(std::string_view text, const std::string& name) {
  JournalContents c;
  std::size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    ++line_no;
    const std::size_t nl = text.find('\n', pos);
    const bool complete = nl != std::string_view::npos;
    const std::string line(text.substr(pos, complete ? nl - pos : std::string_view::npos));
    if (!complete) {
      // The engine counts a line as written only after its newline reached the disk (one
      // write + fsync), so a line without one was never acknowledged: drop it.
      c.warning = fmt::format(
          "{}:{}: dropped a torn last line ({} bytes, a run interrupted mid-write); nothing "
          "recorded before it is lost",
          name, line_no, line.size());
      break;
    }
    json j;
    // Nesting depth and repeated keys (aecal/core/json_text.hpp), with the journal's line.
    checkJsonText(line, name, line_no);
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {  // a syntax error, or a number overflow (1e999)
      throw ParseError(name, line_no, 0,
                       std::string("not a JSON line (") + e.what() +
                           "); the journal is damaged: fix or remove this line");
    }
    try {
      const std::string type = j.at("type").get<std::string>();
      if (line_no == 1) {
        if (type != "header" || j.value("format", "") != "aecal-journal")
          throw InvalidArgument("the first line is not an aecal-journal header");
        if (toInt(j.at("version")) > kJournalVersion)
          throw InvalidArgument(fmt::format("journal version {} is newer than this aecal ({})",
                                            toInt(j.at("version")), kJournalVersion));
        c.header = j;
        c.protocol = fromIo([&] {
          return io::protocolFromJson(j.at("protocol"), "protocol", io::Layout::Journal);
        });
        c.teach =
            fromIo([&] { return io::teachFromJson(j.at("teach"), "teach", io::Layout::Journal); });
        c.probe = fromIo([&] { return io::probeFromJson(j.at("probe"), "probe"); });
        c.strategy = j.at("strategy").get<std::string>();
        c.context = j.value("context", json::object());
        if (c.context.is_null()) c.context = json::object();
        if (!c.context.is_object())
          throw InvalidArgument(fmt::format(
              "the header's \"context\" is {}, not an object (aecal writes an object: the "
              "world, devices and simulator config)",
              c.context.type_name()));
        checkContext(c.context);
        for (std::size_t k = 0; k < c.protocol.targets.size(); ++k)
          checkLabel(c.protocol.targets[k].label, fmt::format("protocol target {}", k + 1));
      } else if (type == "origin") {
        c.origin = observationFromJson(j);
      } else if (type == "observation") {
        JournalObservation o = observationFromJson(j);
        for (const std::string& tag : o.observation.tags)
          if (const std::string why = tagProblem(tag); !why.empty())
            throw InvalidArgument("observation " + why);
        if (o.target < 0 || o.target >= static_cast<int>(c.protocol.targets.size()))
          throw InvalidArgument(fmt::format("target {} is not in the protocol (0..{})", o.target,
                                            c.protocol.targets.size() - 1));
        if (c.hasTarget(o.target))
          throw InvalidArgument(fmt::format("target {} is recorded twice", o.target));
        c.observations.push_back(std::move(o));
      } else if (type == "target") {
        const std::size_t index = toIndex(j.at("index"));
        if (index != c.protocol.targets.size())
          throw InvalidArgument(fmt::format("target index {} out of order (expected {})", index,
                                            c.protocol.targets.size()));
        // The line is a protocol target (io's codec) plus "type", "index" and "time_s".
        json target = {{"rotation_rad", j.at("rotation_rad")}, {"ae_xz_mm", j.at("ae_xz_mm")}};
        if (j.contains("label")) target["label"] = j.at("label");
        const ProtocolTarget pt = fromIo(
            [&] { return io::protocolTargetFromJson(target, "target", io::Layout::Journal); });
        checkLabel(pt.label, fmt::format("target {}", index + 1));
        c.protocol.targets.push_back(pt);
      } else if (type == "undo") {
        const int target = toInt(j.at("target"));
        const auto it =
            std::find_if(c.observations.begin(), c.observations.end(),
                         [&](const JournalObservation& o) { return o.target == target; });
        if (it == c.observations.end())
          throw InvalidArgument(fmt::format("undo of target {}, which has no observation", target));
        c.observations.erase(it);
      } else if (type == "skip") {
        const int target = toInt(j.at("target"));
        if (target < 0 || target >= static_cast<int>(c.protocol.targets.size()))
          throw InvalidArgument(
              fmt::format("skip of target {}, which is not in the protocol", target));
        if (!c.isSkipped(target)) c.skipped.push_back(target);
      } else if (type == "end") {
        c.ended = true;
      } else if (type != "estimate" && type != "pause") {
        throw InvalidArgument("unknown line type '" + type + "'");
      }
    } catch (const ParseError&) {
      throw;
    } catch (const std::exception& e) {
      throw ParseError(name, line_no, 0,
                       std::string(e.what()) +
                           "; aecal did not write this line so (edited or damaged): restore it, "
                           "or start a new collection with another --journal (docs/collect.md "
                           "'Journal and resume')");
    }
    c.valid_bytes = nl + 1;
    pos = nl + 1;
  }
  if (c.header.is_null())
    throw ParseError(name, 1, 0,
                     text.empty() ? "the journal is empty (0 bytes): the run that created it "
                                    "stopped before writing its header (older versions of "
                                    "aecal could leave this), so nothing was recorded; delete "
                                    "it and start the collection again"
                                  : "the journal has no complete header line, so nothing was "
                                    "recorded in it; delete it and start the collection again");
  return c;
}

Dataset datasetFromJournal(const JournalContents& contents, const std::string& journal_name) {
  Dataset d;
  d.unit = PointUnit::Millimetre;
  d.probe = contents.probe;
  d.provenance = "aecal collect journal " + journal_name + " (protocol " + contents.protocol.name +
                 ", strategy " + contents.strategy + ")";
  for (const auto& o : contents.observations) d.observations.push_back(o.observation);
  keepReportedPosesIfAll(d.observations);
  return d;
}

void keepReportedPosesIfAll(std::vector<Observation>& observations) {
  const bool all = std::all_of(observations.begin(), observations.end(), [](const Observation& o) {
    return o.reported_base_T_tool.has_value();
  });
  if (all) return;
  for (Observation& o : observations) o.reported_base_T_tool.reset();
}

}  // namespace aecal::collect
