// CSV data set + JSON sidecar (docs/formats.md). One row per observation; the header names
// the columns (any order); the sidecar holds what does not fit a table.
#include <array>
#include <charconv>
#include <cmath>
#include <iterator>
#include <map>

#include <fmt/format.h>

#include "aecal/core/bounds.hpp"
#include "aecal/core/error.hpp"
#include "aecal/io/dataset_io.hpp"
#include "detail.hpp"

namespace aecal::io {

using nlohmann::json;

namespace {

enum Column : int {
  kTime,
  kTx,
  kTy,
  kTz,
  kR11,
  kR12,
  kR13,
  kR21,
  kR22,
  kR23,
  kR31,
  kR32,
  kR33,
  kPx,
  kPz,
  kNtotal,
  kDly,
  kEs,
  kTc,
  kReadingTime,
  kAeSensitivity,
  kTags,
  // The pose groups (detail::kPoseGroups, in that order), twelve columns each as tx_mm..r33:
  // tracker_T_marker (docs/formats.md "Tracker poses"), reported_base_T_tool ("Reported
  // poses"). All or none per group.
  kTrkTx,
  kTrkTy,
  kTrkTz,
  kTrkR11,
  kTrkR12,
  kTrkR13,
  kTrkR21,
  kTrkR22,
  kTrkR23,
  kTrkR31,
  kTrkR32,
  kTrkR33,
  kRepTx,
  kRepTy,
  kRepTz,
  kRepR11,
  kRepR12,
  kRepR13,
  kRepR21,
  kRepR22,
  kRepR23,
  kRepR31,
  kRepR32,
  kRepR33,
  kColumnCount
};

constexpr std::size_t kPoseGroupCount = std::size(detail::kPoseGroups);
constexpr int kGroupColumns = 12;  ///< tx, ty, tz, r11 .. r33
static_assert(kColumnCount == kTrkTx + kGroupColumns * static_cast<int>(kPoseGroupCount),
              "one column group per detail::kPoseGroups entry");

/// The first (tx_mm) column of pose group `g`; ty, tz, r11 .. r33 follow it.
constexpr Column groupFirst(std::size_t g) {
  return static_cast<Column>(kTrkTx + kGroupColumns * static_cast<int>(g));
}

constexpr std::array<const char*, kColumnCount> kNames = {
    "time_s", "tx_mm",  "ty_mm",       "tz_mm", "r11", "r12",         "r13",
    "r21",    "r22",    "r23",         "r31",   "r32", "r33",         "p_x",
    "p_z",    "ntotal", "dly_samples", "es",    "tc",  "reading_t_s", "ae_sensitivity", "tags",
    "tracker_tx_mm", "tracker_ty_mm", "tracker_tz_mm", "tracker_r11", "tracker_r12",
    "tracker_r13", "tracker_r21", "tracker_r22", "tracker_r23", "tracker_r31", "tracker_r32",
    "tracker_r33", "reported_tx_mm", "reported_ty_mm", "reported_tz_mm", "reported_r11",
    "reported_r12", "reported_r13", "reported_r21", "reported_r22", "reported_r23",
    "reported_r31", "reported_r32", "reported_r33"};

/// Pose group `g`'s twelve column names, comma-separated, in the writer's order.
std::string groupHeader(std::size_t g) {
  std::string h;
  for (int k = 0; k < kGroupColumns; ++k)
    h.append(k ? "," : "").append(kNames[static_cast<std::size_t>(groupFirst(g) + k)]);
  return h;
}

constexpr std::array<Column, 14> kRequired = {kTx,  kTy,  kTz,  kR11, kR12, kR13, kR21,
                                              kR22, kR23, kR31, kR32, kR33, kPx,  kPz};
constexpr std::array<Column, 4> kReadingRequired = {kNtotal, kDly, kEs, kTc};

std::string pName(Column c, PointUnit unit) {
  return std::string(kNames[static_cast<std::size_t>(c)]) + "_" + detail::unitName(unit);
}

std::string expectedHeader(PointUnit unit) {
  std::string h = fmt::format(
      "time_s,tx_mm,ty_mm,tz_mm,r11,r12,r13,r21,r22,r23,r31,r32,r33,{},{}"
      "[,ntotal,dly_samples,es,tc,reading_t_s][,ae_sensitivity][,tags]",
      pName(kPx, unit), pName(kPz, unit));
  for (std::size_t g = 0; g < kPoseGroupCount; ++g) h.append("[,").append(groupHeader(g)) += ']';
  return h;
}

struct Field {
  std::string_view text;  ///< trimmed
  std::size_t column;     ///< 1-based byte column of the untrimmed field start
};

std::vector<Field> splitFields(std::string_view line) {
  std::vector<Field> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view f =
        line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
    std::size_t lead = 0;
    while (lead < f.size() && (f[lead] == ' ' || f[lead] == '\t')) ++lead;
    f.remove_prefix(lead);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    out.push_back({f, start + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

/// The data lines of a CSV text, with 1-based line numbers; '\r' of CRLF files stripped.
struct Line {
  std::string_view text;
  std::size_t number;
};

std::vector<Line> splitLines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t start = 0, number = 1;
  while (start <= text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view l = text.substr(start, nl - start);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    lines.push_back({l, number++});
    start = nl + 1;
  }
  // Trailing blank lines (a final newline, an editor's extra lines) are not rows.
  while (!lines.empty() && lines.back().text.find_first_not_of(" \t") == std::string_view::npos) {
    lines.pop_back();
  }
  return lines;
}

class CsvReader {
 public:
  explicit CsvReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(std::size_t line, std::size_t column, const std::string& what) const {
    throw ParseError(file_, line, column, what);
  }

  double number(const Field& f, std::size_t line, Column c) const {
    const char* name = columnName(c);
    if (f.text.empty())
      fail(line, f.column,
           fmt::format("column '{}': expected a number, found an empty field", name));
    double v = 0;
    const char* end = f.text.data() + f.text.size();
    const auto [ptr, ec] = std::from_chars(f.text.data(), end, v);
    if (ec == std::errc::result_out_of_range) {
      fail(line, f.column,
           fmt::format("column '{}': '{}' is out of the range of a double", name, f.text));
    }
    if (ec != std::errc() || ptr != end) {
      fail(line, f.column, fmt::format("column '{}': expected a number, found '{}'", name, f.text));
    }
    if (!std::isfinite(v)) {
      fail(line, f.column,
           fmt::format("column '{}': expected a finite number, found '{}'", name, f.text));
    }
    if (const std::string p = boundProblem(c, v); !p.empty())
      fail(line, f.column, fmt::format("column '{}': {}", name, p));
    return v;
  }

  /// The column's range (aecal/core/bounds.hpp); rotation entries are bounded by the
  /// orthonormality check, ES by ntotal (checked in row()).
  static std::string boundProblem(Column c, double v) {
    if (c >= kTrkTx && (c - kTrkTx) % kGroupColumns < 3) return bounds::lengthProblem(v);
    switch (c) {
      case kTime:
      case kReadingTime:
        return bounds::timeProblem(v);
      case kTx:
      case kTy:
      case kTz:
      case kPx:
      case kPz:
        return bounds::lengthProblem(v);
      case kDly:
        return bounds::delayProblem(v);
      case kNtotal:
        return bounds::ntotalProblem(static_cast<int>(v));
      case kTc:
        return bounds::tcProblem(static_cast<int>(v));
      default:
        return {};
    }
  }

  int integer(const Field& f, std::size_t line, Column c) const {
    const char* name = columnName(c);
    int v = 0;
    const char* end = f.text.data() + f.text.size();
    const auto [ptr, ec] = std::from_chars(f.text.data(), end, v);
    if (f.text.empty() || ec != std::errc() || ptr != end) {
      fail(line, f.column,
           fmt::format("column '{}': expected an integer, found '{}'", name, f.text));
    }
    if (const std::string p = boundProblem(c, v); !p.empty())
      fail(line, f.column, fmt::format("column '{}': {}", name, p));
    return v;
  }

  const char* columnName(Column c) const {
    return c == kPx   ? px_name_.c_str()
           : c == kPz ? pz_name_.c_str()
                      : kNames[static_cast<std::size_t>(c)];
  }

  /// Reads the header; fills index_ (column -> field position, -1 if absent).
  void header(const Line& line, PointUnit unit, const std::string& sidecar) {
    index_.fill(-1);
    const std::vector<Field> fields = splitFields(line.text);
    field_count_ = fields.size();
    for (std::size_t k = 0; k < fields.size(); ++k) {
      std::string_view name = fields[k].text;
      if (k == 0 && name.substr(0, 3) == "\xEF\xBB\xBF") name.remove_prefix(3);  // UTF-8 BOM
      int column = -1;
      for (int c = 0; c < kColumnCount; ++c) {
        if (name == kNames[static_cast<std::size_t>(c)]) column = c;
      }
      for (const Column c : {kPx, kPz}) {
        for (const PointUnit u : {PointUnit::Millimetre, PointUnit::Pixel}) {
          if (name != pName(c, u)) continue;
          if (u != unit) {
            fail(line.number, fields[k].column,
                 fmt::format("column '{}' is in {} but the sidecar '{}' says \"unit\": \"{}\"; "
                             "make them agree",
                             name, detail::unitName(u), sidecar, detail::unitName(unit)));
          }
          column = c;
        }
      }
      if (column < 0) {
        fail(
            line.number, fields[k].column,
            fmt::format("unknown column '{}'; expected the header {}", name, expectedHeader(unit)));
      }
      if (index_[static_cast<std::size_t>(column)] >= 0) {
        fail(line.number, fields[k].column, fmt::format("column '{}' appears twice", name));
      }
      index_[static_cast<std::size_t>(column)] = static_cast<int>(k);
      if (column == kPx) px_name_ = std::string(name);
      if (column == kPz) pz_name_ = std::string(name);
    }
    for (const Column c : kRequired) {
      if (!has(c)) {
        const std::string name =
            c == kPx || c == kPz ? pName(c, unit) : kNames[static_cast<std::size_t>(c)];
        fail(
            line.number, 1,
            fmt::format("missing column '{}'; expected the header {}", name, expectedHeader(unit)));
      }
    }
    const bool any_reading = has(kNtotal) || has(kDly) || has(kEs) || has(kTc) || has(kReadingTime);
    if (any_reading) {
      for (const Column c : kReadingRequired) {
        if (!has(c)) {
          fail(line.number, 1,
               fmt::format("missing column '{}': the raw reading columns ntotal, dly_samples, "
                           "es, tc (and optionally reading_t_s) go together",
                           kNames[static_cast<std::size_t>(c)]));
        }
      }
    }
    for (std::size_t g = 0; g < kPoseGroupCount; ++g) {
      bool any = false;
      for (int k = 0; k < kGroupColumns; ++k) any = any || has(groupFirst(g) + k);
      if (!any) continue;
      for (int k = 0; k < kGroupColumns; ++k) {
        const std::size_t c = static_cast<std::size_t>(groupFirst(g) + k);
        if (!has(static_cast<Column>(c))) {
          fail(line.number, 1,
               fmt::format("missing column '{}': the {} columns {} go together "
                           "(docs/formats.md \"{}\")",
                           kNames[c], detail::kPoseGroups[g].prefix, groupHeader(g),
                           detail::kPoseGroups[g].section));
        }
      }
    }
    if (px_name_.empty()) px_name_ = "p_x";
    if (pz_name_.empty()) pz_name_ = "p_z";
  }

  bool has(Column c) const { return index_[static_cast<std::size_t>(c)] >= 0; }
  bool has(int c) const { return has(static_cast<Column>(c)); }

  /// Rotations projected to SO(3) so far (docs/formats.md "Recorded rotations").
  const detail::RotationRepairs& repairs() const { return repairs_; }

  Observation row(const Line& line) {
    const std::vector<Field> f = splitFields(line.text);
    if (f.size() != field_count_) {
      const std::size_t column =
          f.size() < field_count_ ? line.text.size() + 1 : f[field_count_].column;
      fail(line.number, column,
           fmt::format("expected {} fields (as in the header), found {}{}", field_count_, f.size(),
                       line.text.empty() ? " (an empty line)" : ""));
    }
    for (const Field& x : f) {
      if (!x.text.empty() && x.text.front() == '"') {
        fail(line.number, x.column, "quoted fields are not supported (tags may not contain ',')");
      }
    }
    const auto at = [&](Column c) -> const Field& {
      return f[static_cast<std::size_t>(index_[static_cast<std::size_t>(c)])];
    };
    Observation ob;
    if (has(kTime)) ob.time_s = number(at(kTime), line.number, kTime);
    Eigen::Matrix3d R;
    for (int k = 0; k < 9; ++k) {
      const Column c = static_cast<Column>(kR11 + k);
      R(k / 3, k % 3) = number(at(c), line.number, c);
    }
    Eigen::Vector3d t;
    for (int k = 0; k < 3; ++k) {
      const Column c = static_cast<Column>(kTx + k);
      t(k) = number(at(c), line.number, c);
    }
    if (const std::string p = detail::projectRecordedRotation(R, rows_, repairs_); !p.empty()) {
      fail(line.number, at(kR11).column, "columns r11..r33: " + p);
    }
    ++rows_;
    ob.base_T_tool.linear() = R;
    ob.base_T_tool.translation() = t;
    ob.p_image =
        Eigen::Vector3d(number(at(kPx), line.number, kPx), 0.0, number(at(kPz), line.number, kPz));
    // The AE board's setting (docs/formats.md): empty on a row without one.
    if (has(kAeSensitivity) && !at(kAeSensitivity).text.empty())
      ob.ae_sensitivity = number(at(kAeSensitivity), line.number, kAeSensitivity);
    for (std::size_t g = 0; g < kPoseGroupCount; ++g)
      if (has(groupFirst(g))) ob.*detail::kPoseGroups[g].pose = groupPose(g, at, line);
    if (has(kNtotal)) {
      std::vector<Column> reading{kNtotal, kDly, kEs, kTc};
      if (has(kReadingTime)) reading.push_back(kReadingTime);
      std::size_t empty = 0;
      for (const Column c : reading) empty += at(c).text.empty() ? 1 : 0;
      if (empty == reading.size()) return withTags(ob, f, line);  // no reading on this row
      for (const Column c : reading) {
        if (at(c).text.empty()) {
          fail(line.number, at(c).column,
               fmt::format("column '{}' is empty but other reading columns are not; leave all "
                           "of ntotal, dly_samples, es, tc, reading_t_s empty for a row "
                           "without a raw reading",
                           kNames[static_cast<std::size_t>(c)]));
        }
      }
      AeReading r;
      r.ntotal = integer(at(kNtotal), line.number, kNtotal);
      r.dly_samples = number(at(kDly), line.number, kDly);
      r.es = integer(at(kEs), line.number, kEs);
      if (const std::string p = bounds::esProblem(r.es, r.ntotal); !p.empty())
        fail(line.number, at(kEs).column, "column 'es': " + p);
      r.tc = integer(at(kTc), line.number, kTc);
      if (has(kReadingTime)) r.t_s = number(at(kReadingTime), line.number, kReadingTime);
      ob.reading = r;
    }
    return withTags(ob, f, line);
  }

  /// Rotations of pose group g's columns projected so far (their own warning: a tracker's
  /// export rounds, the robot's need not).
  const detail::RotationRepairs& groupRepairs(std::size_t g) const { return group_repairs_[g]; }

 private:
  /// The row's pose of group `g` (detail::kPoseGroups): all twelve columns filled (a data set
  /// with the group has its pose on every row, docs/formats.md "Tracker poses").
  template <class At>
  Eigen::Isometry3d groupPose(std::size_t g, const At& at, const Line& line) {
    const detail::PoseGroup& group = detail::kPoseGroups[g];
    const Column first = groupFirst(g);
    for (int k = 0; k < kGroupColumns; ++k) {
      const Column col = static_cast<Column>(first + k);
      if (at(col).text.empty()) {
        fail(line.number, at(col).column,
             fmt::format("column '{}' is empty: a data set with the {} columns has a {} on "
                         "every row (docs/formats.md \"{}\"); drop the rows without one, or "
                         "the {} columns",
                         kNames[static_cast<std::size_t>(col)], group.prefix, group.noun,
                         group.section, group.prefix));
      }
    }
    Eigen::Matrix3d R;
    for (int k = 0; k < 9; ++k) {
      const Column c = static_cast<Column>(first + 3 + k);
      R(k / 3, k % 3) = number(at(c), line.number, c);
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int k = 0; k < 3; ++k) {
      const Column c = static_cast<Column>(first + k);
      T.translation()(k) = number(at(c), line.number, c);
    }
    if (const std::string p = detail::projectRecordedRotation(R, rows_ - 1, group_repairs_[g]);
        !p.empty()) {
      const Column r11 = static_cast<Column>(first + 3);
      fail(line.number, at(r11).column,
           fmt::format("columns {}_r11..{}_r33: {}", group.prefix, group.prefix, p));
    }
    T.linear() = R;
    return T;
  }

  Observation withTags(Observation ob, const std::vector<Field>& f, const Line& line) const {
    if (!has(kTags)) return ob;
    const Field& tags = f[static_cast<std::size_t>(index_[kTags])];
    if (tags.text.empty()) return ob;
    std::size_t start = 0;
    while (true) {
      const std::size_t semi = tags.text.find(';', start);
      const std::string tag(
          tags.text.substr(start, semi == std::string_view::npos ? tags.text.npos : semi - start));
      if (const std::string p = detail::tagProblem(tag); !p.empty()) {
        // Column of this tag: trimmed field start + offset within the field.
        const std::size_t lead = static_cast<std::size_t>(tags.text.data() - line.text.data());
        fail(line.number, lead + start + 1, "column 'tags': " + p + " (tags are separated by ';')");
      }
      ob.tags.push_back(tag);
      if (semi == std::string_view::npos) break;
      start = semi + 1;
    }
    return ob;
  }

  std::string file_;
  std::size_t rows_ = 0;  ///< data rows read so far (the observation index)
  detail::RotationRepairs repairs_;
  detail::RotationRepairs group_repairs_[kPoseGroupCount];
  std::array<int, kColumnCount> index_{};
  std::size_t field_count_ = 0;
  std::string px_name_, pz_name_;
};

}  // namespace

void writeDatasetCsv(const Dataset& dataset, const std::filesystem::path& csv_path,
                     const std::filesystem::path& sidecar_path) {
  detail::validateForWrite(dataset);
  bool any_reading = false, any_tags = false, any_sensitivity = false;
  bool any_group[kPoseGroupCount] = {};  // then on all observations (validated)
  for (const Observation& ob : dataset.observations) {
    any_reading = any_reading || ob.reading.has_value();
    any_sensitivity = any_sensitivity || ob.ae_sensitivity.has_value();
    any_tags = any_tags || !ob.tags.empty();
    for (std::size_t g = 0; g < kPoseGroupCount; ++g)
      any_group[g] = any_group[g] || (ob.*detail::kPoseGroups[g].pose).has_value();
  }
  std::string csv =
      fmt::format("time_s,tx_mm,ty_mm,tz_mm,r11,r12,r13,r21,r22,r23,r31,r32,r33,{},{}",
                  pName(kPx, dataset.unit), pName(kPz, dataset.unit));
  if (any_reading) csv += ",ntotal,dly_samples,es,tc,reading_t_s";
  if (any_sensitivity) csv += ",ae_sensitivity";
  if (any_tags) csv += ",tags";
  for (std::size_t g = 0; g < kPoseGroupCount; ++g)
    if (any_group[g]) csv.append(1, ',').append(groupHeader(g));
  csv += '\n';
  const auto num = [](double v) { return detail::formatDouble(v); };
  detail::ojson profiles = detail::ojson::array();
  for (std::size_t i = 0; i < dataset.observations.size(); ++i) {
    const Observation& ob = dataset.observations[i];
    const Eigen::Matrix3d R = ob.base_T_tool.linear();
    const Eigen::Vector3d t = ob.base_T_tool.translation();
    csv += num(ob.time_s);
    // append() rather than "," + s: GCC 12 reports a false -Wrestrict on the latter.
    const auto field = [&csv](const std::string& s) { csv.append(1, ',').append(s); };
    for (int k = 0; k < 3; ++k) field(num(t(k)));
    for (int k = 0; k < 9; ++k) field(num(R(k / 3, k % 3)));
    field(num(ob.p_image.x()));
    field(num(ob.p_image.z()));
    if (any_reading) {
      if (ob.reading) {
        const AeReading& r = *ob.reading;
        csv += fmt::format(",{},{},{},{},{}", r.ntotal, num(r.dly_samples), r.es, r.tc, num(r.t_s));
      } else {
        csv += ",,,,,";
      }
    }
    if (any_sensitivity) {
      csv += ",";
      if (ob.ae_sensitivity) csv += num(*ob.ae_sensitivity);
    }
    if (any_tags) {
      csv += ",";
      for (std::size_t k = 0; k < ob.tags.size(); ++k) csv.append(k ? ";" : "").append(ob.tags[k]);
    }
    for (std::size_t g = 0; g < kPoseGroupCount; ++g) {
      if (!any_group[g]) continue;
      const Eigen::Matrix4d M = (ob.*detail::kPoseGroups[g].pose)->matrix();
      for (int k = 0; k < 3; ++k) field(num(M(k, 3)));
      for (int k = 0; k < 9; ++k) field(num(M(k / 3, k % 3)));
    }
    csv += '\n';
    if (!ob.tc_profile.empty()) {
      profiles.push_back({{"observation", i}, {"profile", detail::tcProfileToJson(ob.tc_profile)}});
    }
  }
  detail::ojson side = {
      {"format", "aecal-dataset-sidecar"},           {"version", kDatasetFormatVersion},
      {"data_file", csv_path.filename().string()},   {"unit", detail::unitName(dataset.unit)},
      {"probe", detail::probeToJson(dataset.probe)}, {"provenance", dataset.provenance}};
  if (dataset.truth) side["truth"] = detail::truthToJson(*dataset.truth);
  if (!profiles.empty()) side["tc_profiles"] = std::move(profiles);
  // Sidecar first: a CSV without its sidecar is unreadable, a stale sidecar next to the old
  // CSV is at least consistent until the CSV is replaced.
  detail::writeTextFile(sidecar_path, detail::prettyJson(side));
  detail::writeTextFile(csv_path, csv);
}

Dataset readDatasetCsv(const std::filesystem::path& csv_path,
                       const std::filesystem::path& sidecar_path) {
  const std::string csv_name = csv_path.string();
  const std::string side_name = sidecar_path.string();
  std::error_code ec;
  if (std::filesystem::exists(csv_path, ec) && !std::filesystem::exists(sidecar_path, ec)) {
    throw ParseError(
        csv_name, 0, 0,
        fmt::format("no sidecar: looked for '{}', which holds the unit of p (mm or px), the "
                    "probe geometry and the speed of sound. Create it next to the CSV, e.g.\n"
                    "{{\"format\": \"aecal-dataset-sidecar\", \"version\": 1, \"unit\": \"mm\",\n"
                    " \"probe\": {{\"element_count\": 128, \"aperture_mm\": 38, "
                    "\"sampling_rate_hz\": 40000000,\n"
                    "           \"sos_m_per_s\": 1540, \"depth_mm\": 40}}}}\n"
                    "(see docs/formats.md)",
                    side_name));
  }
  const std::string text = detail::readTextFile(csv_path, "data set");
  const std::string side_text = detail::readTextFile(sidecar_path, "data-set sidecar");
  return parseDatasetCsv(text, side_text, csv_name, side_name);
}

Dataset parseDatasetCsv(std::string_view text, std::string_view side_text,
                        const std::string& csv_name, const std::string& side_name) {
  // Sidecar.
  const detail::JsonSource side_src{side_name, side_text};
  const json side_json = detail::parseJsonText(side_text, side_name);
  const detail::JsonCursor sc(side_json, side_src);
  sc.checkFormat("aecal-dataset-sidecar", kDatasetFormatVersion);
  sc.requireObject(
      {"format", "version", "data_file", "unit", "probe", "provenance", "truth", "tc_profiles"});
  Dataset d;
  d.unit = detail::unitFromJson(sc.member("unit"));
  d.probe = detail::probeFromJson(sc.member("probe"));
  if (const auto p = sc.optionalMember("provenance")) d.provenance = p->string();
  if (const auto t = sc.optionalMember("truth")) d.truth = detail::truthFromJson(*t);
  if (const auto f = sc.optionalMember("data_file")) f->string();  // informative only

  // CSV.
  const std::vector<Line> lines = splitLines(text);
  CsvReader reader(csv_name);
  if (lines.empty()) {
    reader.fail(1, 1, "empty file: expected the header line " + expectedHeader(d.unit));
  }
  reader.header(lines.front(), d.unit, side_name);
  d.observations.reserve(lines.size() - 1);
  for (std::size_t k = 1; k < lines.size(); ++k) d.observations.push_back(reader.row(lines[k]));
  if (std::string w = reader.repairs().warning(csv_name); !w.empty()) {
    d.warnings.push_back(std::move(w));
  }
  for (std::size_t g = 0; g < kPoseGroupCount; ++g) {
    if (std::string w = reader.groupRepairs(g).warning(
            fmt::format("{} ({} columns)", csv_name, detail::kPoseGroups[g].prefix));
        !w.empty())
      d.warnings.push_back(std::move(w));
  }

  if (const auto profiles = sc.optionalMember("tc_profiles")) {
    const std::size_t n = profiles->arraySize();
    for (std::size_t k = 0; k < n; ++k) {
      const detail::JsonCursor e = profiles->element(k);
      e.requireObject({"observation", "profile"});
      const detail::JsonCursor idx = e.member("observation");
      const std::size_t i = idx.index();
      if (i >= d.observations.size()) {
        idx.fail(fmt::format("observation {} does not exist: '{}' has {} rows (0-based index)", i,
                             csv_name, d.observations.size()));
      }
      if (!d.observations[i].tc_profile.empty())
        idx.fail(fmt::format("a second TC profile for observation {}", i));
      d.observations[i].tc_profile = detail::tcProfileFromJson(e.member("profile"));
      if (d.observations[i].tc_profile.empty())
        e.member("profile").fail("an empty TC profile; omit it instead");
    }
  }
  return d;
}

}  // namespace aecal::io
