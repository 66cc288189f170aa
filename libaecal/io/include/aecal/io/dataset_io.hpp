#pragma once
/// \file
/// Data-set files (docs/formats.md): CSV with a JSON sidecar, or one JSON file.
///
/// CSV `data.csv` holds one observation per row, base_T_tool as translation [mm] and a
/// row-major rotation matrix, p = (x, 0, z) as two columns, optional raw AE reading columns and
/// tags; its sidecar `data.meta.json` (same stem) holds the unit of p, the probe geometry, the
/// speed of sound, the provenance, optional ground truth and the TC profiles. A `.json` data
/// set holds all of it in one file. Doubles are written in their shortest round-trip form, so
/// write -> read reproduces every number bit for bit.
///
/// Every malformed input throws aecal::ParseError naming file, line, column and what was
/// expected; nothing is skipped silently.

#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "aecal/core/dataset.hpp"

namespace aecal::io {

/// Version of the data-set formats written by this library ("version" in the JSON files).
inline constexpr int kDatasetFormatVersion = 1;

/// The sidecar that belongs to a CSV data set: `dir/stem.csv` -> `dir/stem.meta.json`.
std::filesystem::path sidecarPathFor(const std::filesystem::path& csv_path);

/// Reads a data set; the format is chosen by extension: `.csv` (CSV + sidecar, see
/// sidecarPathFor) or `.json` (one file). Throws ParseError for malformed content, IoError when
/// a file cannot be opened (the message names the path), InvalidArgument for another extension.
Dataset readDataset(const std::filesystem::path& path);

/// Writes a data set; `.csv` writes the CSV and its sidecar, `.json` one file. Throws
/// InvalidArgument for data the format cannot hold (non-finite numbers, p_image.y() != 0,
/// a tag with ',', ';', '"' or a line break) and IoError when a file cannot be written.
void writeDataset(const Dataset& dataset, const std::filesystem::path& path);

/// CSV + sidecar reader with explicit paths (readDataset uses sidecarPathFor(csv_path)).
Dataset readDatasetCsv(const std::filesystem::path& csv_path,
                       const std::filesystem::path& sidecar_path);

/// CSV + sidecar writer with explicit paths.
void writeDatasetCsv(const Dataset& dataset, const std::filesystem::path& csv_path,
                     const std::filesystem::path& sidecar_path);

/// Parses a CSV data set and its sidecar from memory (what readDatasetCsv does after reading
/// the files); the names appear in errors, which carry line and column as for files.
Dataset parseDatasetCsv(std::string_view csv_text, std::string_view sidecar_text,
                        const std::string& csv_name, const std::string& sidecar_name);

/// Parses the one-file JSON form from text; errors carry line and column.
Dataset parseDatasetJson(std::string_view text, const std::string& source_name);

/// The one-file JSON form of a data set ("format": "aecal-dataset").
nlohmann::json datasetToJson(const Dataset& dataset);

/// Parses the one-file JSON form; `source_name` names the origin in error messages (no line
/// or column is known for an already parsed value, so errors carry the JSON pointer).
Dataset datasetFromJson(const nlohmann::json& j, const std::string& source_name);

/// Checksums of the files a data set is stored in, for CalibrationResult::input_sha256:
/// `"data.csv:<hex>, data.meta.json:<hex>"` for CSV, `"data.json:<hex>"` for JSON (file names
/// without directories; each hex digest is what `sha256sum` prints).
std::string datasetSha256(const std::filesystem::path& path);

/// A data set and the checksums of the very bytes it was parsed from (datasetSha256's form).
struct ChecksummedDataset {
  Dataset dataset;
  std::string sha256;
};

/// readDataset and datasetSha256 in one pass: each file is read once and hashed on a second
/// thread while its text is parsed, off the critical path when a second core is free
/// (docs/benchmarks.md "Input checksum"). Errors as readDataset.
ChecksummedDataset readDatasetChecksummed(const std::filesystem::path& path);

}  // namespace aecal::io
