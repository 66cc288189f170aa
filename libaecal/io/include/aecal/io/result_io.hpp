#pragma once
/// \file
/// The canonical result JSON of a calibration ("format": "aecal-result", "version": 1;
/// docs/formats.md). X is stored as a row-major 4x4 matrix (authoritative, exact round trip)
/// and, for humans, as a unit quaternion (w, x, y, z) and a translation [mm].

#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "aecal/core/result.hpp"

namespace aecal::io {

/// Version of the result schema written by this library.
inline constexpr int kResultFormatVersion = 1;

/// The result as JSON. Non-finite numbers (e.g. an infinite condition number) are written as
/// the strings "Infinity", "-Infinity", "NaN", since JSON has no literal for them.
nlohmann::json resultToJson(const CalibrationResult& result);

/// Validates and parses a result JSON. Errors are ParseError whose message names
/// `source_name` and the JSON pointer of the bad field ("/tool_T_image/matrix/1/2"). Unknown
/// top-level keys are allowed (they are `extra`, see writeResult); unknown keys inside the
/// known objects are errors. The rotation of X must be orthonormal within 1e-6, and a stored
/// quaternion / translation must agree with the matrix within 1e-6.
CalibrationResult resultFromJson(const nlohmann::json& j, const std::string& source_name);

/// Writes resultToJson(result) with `extra`'s top-level keys merged in (e.g. "truth_errors",
/// "provenance"). `extra` must be an object or null, and may not redefine a schema key
/// (InvalidArgument naming the key). Throws IoError when the file cannot be written.
void writeResult(const CalibrationResult& result, const std::filesystem::path& path,
                 const nlohmann::json& extra = {});

/// Parses and validates result JSON text; errors carry line and column as for files.
CalibrationResult parseResult(std::string_view text, const std::string& source_name);

/// Reads and validates a result file; ParseError carries the file's line and column of the
/// bad field as well as its JSON pointer.
CalibrationResult readResult(const std::filesystem::path& path);

}  // namespace aecal::io
