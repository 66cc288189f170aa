#pragma once
/// \file
/// Internal helpers of aecal::io (not installed): whole-file text I/O, number formatting,
/// JSON access with error locations, and shared validation.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "aecal/core/dataset.hpp"
#include "aecal/io/codecs.hpp"

namespace aecal::io::detail {

/// Key-ordered JSON, used to build files so "format" and "version" come first.
using ojson = nlohmann::ordered_json;

/// Deep copy between nlohmann::json and ordered_json (numbers copied exactly).
template <class To, class From>
To convertJson(const From& v) {
  using T = nlohmann::detail::value_t;
  switch (v.type()) {
    case T::object: {
      To o = To::object();
      for (auto it = v.begin(); it != v.end(); ++it) o[it.key()] = convertJson<To>(*it);
      return o;
    }
    case T::array: {
      To a = To::array();
      for (const auto& x : v) a.push_back(convertJson<To>(x));
      return a;
    }
    case T::string:
      return v.template get<std::string>();
    case T::boolean:
      return v.template get<bool>();
    case T::number_integer:
      return v.template get<std::int64_t>();
    case T::number_unsigned:
      return v.template get<std::uint64_t>();
    case T::number_float:
      return v.template get<double>();
    default:
      return nullptr;
  }
}

/// JSON text for humans: 2-space indent, arrays and objects of scalars on one line when they
/// fit in 100 columns (so a 4x4 matrix is four lines), numbers as nlohmann writes them
/// (shortest round-trip form), a final newline.
std::string prettyJson(const ojson& v);

/// Whole file as bytes by the input policy (aecal/core/input_file.hpp: regular files only, at
/// most 2 GiB); IoError naming `what`, the path and what it really is.
std::string readTextFile(const std::filesystem::path& path, std::string_view what);

/// Writes `text` to `path` by the output policy (aecal/io/output.hpp: a temporary file and a
/// rename for regular files, special files written directly). IoError naming the path.
void writeTextFile(const std::filesystem::path& path, std::string_view text);

/// 1-based (line, column) of byte `offset` in `text`; column counts bytes.
std::pair<std::size_t, std::size_t> lineColumn(std::string_view text, std::size_t offset);

/// Shortest decimal form that reads back to the same double (at most 17 significant digits).
std::string formatDouble(double v);

/// Tolerance on |R^T R - I| entries for a rotation read from a file.
inline constexpr double kOrthonormalTolerance = 1e-6;

/// Empty when R is a rotation (orthonormal within kOrthonormalTolerance, det > 0); otherwise
/// the problem in words with the numbers.
std::string rotationProblem(const Eigen::Matrix3d& R);

/// How far a recorded pose's rotation (a data set's base_T_tool: a robot's or tracker's export)
/// may be from SO(3) and still be read: |R^T R - I| entries up to 1e-2 (a tracker's export
/// rounded to a few digits is off by ~1e-3). Such a rotation is projected to the nearest
/// rotation (docs/formats.md "Recorded rotations").
inline constexpr double kRecordedRotationTolerance = 1e-2;

/// The projections one read made, for its warning.
struct RotationRepairs {
  std::size_t count = 0;
  double largest = 0;          ///< largest |R^T R - I| entry projected
  std::size_t largest_at = 0;  ///< 0-based observation of `largest`
  /// One sentence for Dataset::warnings; empty when nothing was projected.
  std::string warning(std::string_view source) const;
};

/// For a recorded pose: empty when R is a rotation within kOrthonormalTolerance; when it is
/// within kRecordedRotationTolerance (and det > 0), replaces R by its nearest rotation (SVD
/// U V^T), notes it in `repairs` and returns empty; otherwise the problem in words.
std::string projectRecordedRotation(Eigen::Matrix3d& R, std::size_t observation,
                                    RotationRepairs& repairs);

/// An optional pose of every observation beside base_T_tool, stored as base_T_tool is (CSV:
/// twelve columns PREFIX_tx_mm .. PREFIX_r33; JSON: a row-major 4x4 under `key`), on all
/// observations or on none, its rotations read as recorded ones with their own warning. One
/// mechanism for every such group (docs/formats.md "Tracker poses", "Reported poses").
struct PoseGroup {
  std::optional<Eigen::Isometry3d> Observation::*pose;
  const char* key;      ///< the JSON key and the name in messages: "tracker_T_marker"
  const char* prefix;   ///< of the CSV columns: "tracker" (tracker_tx_mm .. tracker_r33)
  const char* noun;     ///< what one is, in messages: "tracker pose"
  const char* section;  ///< its section of docs/formats.md: "Tracker poses"
};

/// The groups, in the order the CSV writer puts their columns (after all others).
inline constexpr PoseGroup kPoseGroups[] = {
    {&Observation::tracker_T_marker, "tracker_T_marker", "tracker", "tracker pose",
     "Tracker poses"},
    {&Observation::reported_base_T_tool, "reported_base_T_tool", "reported", "reported pose",
     "Reported poses"},
};

/// True when `s` is well-formed UTF-8 (no overlong forms, surrogates or values > U+10FFFF).
bool isValidUtf8(std::string_view s);

/// Empty when `tag` can be stored in both formats; otherwise why not.
std::string tagProblem(const std::string& tag);

/// Throws InvalidArgument if the data set cannot be written losslessly (non-finite numbers,
/// p.y != 0, bad tags, a pose that is not rigid).
void validateForWrite(const Dataset& dataset);

/// "mm" / "px".
std::string unitName(PointUnit unit);

/// Byte offset in `text` of the value at the JSON pointer `tokens`, or of the deepest
/// existing ancestor when the path does not fully exist. nullopt if `text` is not JSON.
std::optional<std::size_t> locateJsonPointer(std::string_view text,
                                             const std::vector<std::string>& tokens);

/// Parses `text` as JSON; a syntax error becomes a ParseError at its line and column.
nlohmann::json parseJsonText(std::string_view text, const std::string& source_name);

/// The origin of a JSON value for error messages: a name and, when known, the text it was
/// parsed from (to turn a JSON pointer into a line and column).
struct JsonSource {
  std::string name;
  std::string_view text;  ///< empty when unknown
};

/// Read access to a JSON value that knows where it is: every failed expectation throws a
/// ParseError naming the source, the line/column (when the text is known), the JSON pointer
/// and what was expected.
class JsonCursor {
 public:
  JsonCursor(const nlohmann::json& root, const JsonSource& source);

  const nlohmann::json& value() const { return *value_; }
  /// The name of the file (or text) this value was read from.
  const std::string& sourceName() const { return source_->name; }
  /// RFC 6901 pointer of this value ("" for the root).
  std::string pointer() const;
  /// Words added to every message (e.g. "target 3 \"rot_x+30\"").
  JsonCursor withContext(std::string context) const;

  [[noreturn]] void fail(const std::string& message) const;
  /// fail("expected <expected>, found <the value>").
  [[noreturn]] void expected(const std::string& what) const;

  bool isNull() const { return value_->is_null(); }
  /// Requires an object whose keys are all in `allowed`.
  void requireObject(std::initializer_list<std::string_view> allowed) const;
  /// Requires an object (keys unchecked).
  void requireObject() const;
  /// The member `key` of an object; fails naming the key's pointer when absent.
  JsonCursor member(std::string_view key) const;
  /// The member `key`, or nullopt when it is absent or null.
  std::optional<JsonCursor> optionalMember(std::string_view key) const;
  /// Requires an array, optionally of exactly `expected_size` elements.
  std::size_t arraySize(std::optional<std::size_t> expected_size = std::nullopt) const;
  JsonCursor element(std::size_t i) const;

  /// A finite number.
  double finiteNumber() const;
  /// finiteNumber() checked by `problem` (aecal/core/bounds.hpp), which fails here when it says
  /// what is wrong: e.g. boundedNumber(bounds::timeProblem).
  double boundedNumber(std::string (*problem)(double)) const;
  /// A length [mm] within bounds::kMaxLengthMm.
  double lengthMm() const;
  /// A number, or one of the strings "Infinity", "-Infinity", "NaN".
  double numberOrNonFinite() const;
  int integer() const;
  std::size_t index() const;
  bool boolean() const;
  std::string string() const;
  /// An array of N finite numbers.
  template <int N>
  Eigen::Matrix<double, N, 1> vector() const {
    arraySize(N);
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = element(static_cast<std::size_t>(i)).finiteNumber();
    return v;
  }
  /// Rows x Cols as an array of row arrays; numbers finite unless `allow_non_finite`.
  template <int Rows, int Cols>
  Eigen::Matrix<double, Rows, Cols> matrix(bool allow_non_finite = false) const {
    arraySize(Rows);
    Eigen::Matrix<double, Rows, Cols> m;
    for (int r = 0; r < Rows; ++r) {
      const JsonCursor row = element(static_cast<std::size_t>(r));
      row.arraySize(Cols);
      for (int c = 0; c < Cols; ++c) {
        const JsonCursor e = row.element(static_cast<std::size_t>(c));
        m(r, c) = allow_non_finite ? e.numberOrNonFinite() : e.finiteNumber();
      }
    }
    return m;
  }
  /// N lengths [mm] (lengthMm()).
  template <int N>
  Eigen::Matrix<double, N, 1> lengthsMm() const {
    arraySize(N);
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = element(static_cast<std::size_t>(i)).lengthMm();
    return v;
  }
  /// A rigid transform as a row-major 4x4 (last row exactly 0 0 0 1, rotation checked,
  /// translation a length within bounds::kMaxLengthMm). With `repairs`, a recorded pose: a
  /// rotation near SO(3) is projected (projectRecordedRotation).
  Eigen::Isometry3d rigidTransform(RotationRepairs* repairs = nullptr,
                                   std::size_t observation = 0) const;
  /// Requires "format" == `format` and "version" <= `max_version`; returns the version.
  int checkFormat(std::string_view format, int max_version) const;

 private:
  JsonCursor(const nlohmann::json* value, std::vector<std::string> path, const JsonSource* source,
             std::string context);
  const nlohmann::json* value_;
  std::vector<std::string> path_;
  const JsonSource* source_;
  std::string context_;
};

/// JSON of a rigid transform: row-major 4x4.
ojson transformToJson(const Eigen::Isometry3d& T);
/// A finite number as JSON, or "Infinity" / "-Infinity" / "NaN".
ojson numberToJson(double v);

/// Which keys a probe object has: all five, or all but the speed of sound (the teach file's:
/// the speed of sound comes from the water when collecting).
/// A pose at `c` in `layout` (aecal/io/codecs.hpp): four rows (rigidTransform) or 16 numbers.
Eigen::Isometry3d poseFromCursor(const JsonCursor& c, Layout layout);

enum class ProbeKeys { WithSos, WithoutSos };
/// Probe geometry <-> JSON {"element_count", "aperture_mm", "sampling_rate_hz", "sos_m_per_s",
/// "depth_mm"} (WithoutSos: no "sos_m_per_s"; reading leaves ProbeGeometry's default).
/// Reading requires all keys, no others, a positive integer element count and positive finite
/// numbers.
ojson probeToJson(const ProbeGeometry& probe, ProbeKeys keys = ProbeKeys::WithSos);
ProbeGeometry probeFromJson(const JsonCursor& c, ProbeKeys keys = ProbeKeys::WithSos);
/// Ground truth <-> JSON {"tool_T_image", "P_base_mm", "sos_true_m_per_s"}.
ojson truthToJson(const GroundTruth& truth);
GroundTruth truthFromJson(const JsonCursor& c);
/// TC profile <-> JSON {"y_mm": [...], "tc": [...]} (equal lengths).
ojson tcProfileToJson(const std::vector<TcSample>& profile);
std::vector<TcSample> tcProfileFromJson(const JsonCursor& c);
/// "mm" -> Millimetre, "px" -> Pixel; otherwise fails at the cursor.
PointUnit unitFromJson(const JsonCursor& c);

/// The one-file JSON data set, key-ordered (datasetToJson converts it).
ojson datasetToOrderedJson(const Dataset& dataset);

}  // namespace aecal::io::detail
