#pragma once
/// Properties every aecal::io parser must keep on arbitrary bytes, shared by the libFuzzer
/// target (fuzz_io_parsers.cpp) and the corpus replay test (test_fuzz_corpus.cpp).
///
/// Input: byte 0 selects the parser (mod 4): 0 CSV data set (the rest split at the first NUL
/// into CSV text | sidecar text), 1 JSON data set, 2 result JSON, 3 protocol JSON.
/// Properties:
///   1. the parser returns or throws aecal::ParseError, nothing else;
///   2. a ParseError names one of the input's names and a line/column inside that text
///      (or 0 = unknown);
///   3. what parses is writable and reads back to the same JSON (lossless).

#include <algorithm>
#include <cstdint>
#include <exception>
#include <string>
#include <string_view>

#include "aecal/core/error.hpp"
#include "aecal/io/io.hpp"

namespace aecal::io::fuzz {

inline bool insideText(std::string_view text, std::size_t line, std::size_t column) {
  if (line == 0) return column == 0;
  std::size_t start = 0;
  for (std::size_t l = 1; l < line; ++l) {
    const std::size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) return false;
    start = nl + 1;
  }
  std::size_t end = text.find('\n', start);
  if (end == std::string_view::npos) end = text.size();
  // Column end - start + 1 is "just past the last character" (a missing field).
  return column >= 1 && column <= end - start + 1;
}

/// Empty string when every property holds, otherwise the violated one.
inline std::string checkInvariants(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return {};
  const int selector = data[0] % 4;
  const std::string_view all(reinterpret_cast<const char*>(data) + 1, size - 1);
  std::string_view text = all, sidecar;
  if (selector == 0) {
    const std::size_t nul = all.find('\0');
    text = all.substr(0, nul);
    sidecar = nul == std::string_view::npos ? std::string_view() : all.substr(nul + 1);
  }
  try {
    switch (selector) {
      case 0: {
        const Dataset d = parseDatasetCsv(text, sidecar, "in.csv", "in.meta.json");
        const nlohmann::json j = datasetToJson(d);
        if (datasetToJson(datasetFromJson(j, "again")) != j) return "CSV data set not lossless";
        break;
      }
      case 1: {
        const Dataset d = parseDatasetJson(text, "in.json");
        const nlohmann::json j = datasetToJson(d);
        if (datasetToJson(datasetFromJson(j, "again")) != j) return "JSON data set not lossless";
        break;
      }
      case 2: {
        const CalibrationResult r = parseResult(text, "in.json");
        const nlohmann::json j = resultToJson(r);
        if (resultToJson(resultFromJson(j, "again")) != j) return "result not lossless";
        break;
      }
      default: {
        const Protocol p = parseProtocol(text, "in.json");
        const Protocol q = protocolFromJson(protocolToJson(p), "again");
        if (q.targets.size() != p.targets.size() || q.name != p.name) return "protocol changed";
        for (std::size_t i = 0; i < p.targets.size(); ++i) {
          if (q.targets[i].ae_xz_mm != p.targets[i].ae_xz_mm ||
              q.targets[i].label != p.targets[i].label) {
            return "protocol target changed";
          }
        }
        break;
      }
    }
  } catch (const ParseError& e) {
    const std::string_view where = e.file() == "in.meta.json" ? sidecar : text;
    if (e.file() != "in.csv" && e.file() != "in.meta.json" && e.file() != "in.json") {
      return "ParseError names an unknown file: " + e.file();
    }
    if (!insideText(where, e.line(), e.column())) {
      return "ParseError location outside the text: " + std::string(e.what());
    }
  } catch (const std::exception& e) {
    return std::string("unexpected exception: ") + e.what();
  }
  return {};
}

}  // namespace aecal::io::fuzz
