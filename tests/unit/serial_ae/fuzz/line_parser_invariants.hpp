#pragma once
/// \file
/// Properties of the AE line parser that hold for ANY input bytes, checked by the libFuzzer
/// target (fuzz_ae_line_parser.cpp) and, on the committed seed corpus, by the unit tests.
///
/// Input layout: byte 0 picks the line format (separator, column order, an extra skipped
/// column), byte 1 the line buffer bound and how the stream is cut into feed() calls, the rest
/// is the byte stream.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "aecal/serial_ae/line_parser.hpp"

namespace aecal::serial_ae::fuzz {

/// The line format selected by `selector` (deterministic; always valid).
inline LineFormat formatFromSelector(std::uint8_t selector, std::uint8_t bound_selector) {
  constexpr std::array<char, 5> kSeparators{',', ';', ' ', '\t', '|'};
  LineFormat format;
  format.separator = kSeparators[selector % kSeparators.size()];
  std::array<Field, 4> order{Field::Ntotal, Field::Dly, Field::Es, Field::Tc};
  for (int i = 0; i < (selector / 5) % 24; ++i) std::next_permutation(order.begin(), order.end());
  format.fields.assign(order.begin(), order.end());
  if ((selector / 120) % 2 == 1) format.fields.insert(format.fields.begin(), Field::Skip);
  constexpr std::array<std::size_t, 4> kBounds{8, 16, 32, 128};
  format.max_line_bytes = kBounds[bound_selector % kBounds.size()];
  return format;
}

inline bool sameReading(const AeReading& a, const AeReading& b) {
  return a.ntotal == b.ntotal && a.dly_samples == b.dly_samples && a.es == b.es && a.tc == b.tc;
}

/// Check every property; returns "" if all hold, else a description of the first violation.
inline std::string checkInvariants(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return "";
  const LineFormat format = formatFromSelector(data[0], data[1]);
  const std::string_view stream(reinterpret_cast<const char*>(data + 2), size - 2);

  // 1. Feeding all at once or cut anywhere gives the same readings and counts.
  LineParser whole(format);
  std::vector<AeReading> whole_out;
  whole.feed(stream, whole_out);
  LineParser cut(format);
  std::vector<AeReading> cut_out;
  std::uint32_t lcg = 0x9E3779B9u ^ data[1];
  for (std::size_t pos = 0; pos < stream.size();) {
    lcg = lcg * 1664525u + 1013904223u;
    const std::size_t n = std::min<std::size_t>(stream.size() - pos, 1 + (lcg >> 24) % 17);
    cut.feed(stream.substr(pos, n), cut_out);
    pos += n;
  }
  if (!(whole.stats() == cut.stats())) return "stats depend on how the stream is cut";
  if (whole_out.size() != cut_out.size()) return "reading count depends on how the stream is cut";
  for (std::size_t i = 0; i < whole_out.size(); ++i) {
    if (!sameReading(whole_out[i], cut_out[i])) return "readings depend on how the stream is cut";
  }

  // 2. Accounting: every byte counted, every line end closes exactly one line, the partial
  //    line stays bounded, one reading per valid line.
  const ParserStats& s = whole.stats();
  if (s.bytes != stream.size()) return "bytes counted != bytes fed";
  if (s.lines_ok != whole_out.size()) return "lines_ok != readings returned";
  const auto line_ends = static_cast<std::uint64_t>(
      std::count_if(stream.begin(), stream.end(), [](char c) { return c == '\n' || c == '\r'; }));
  const std::uint64_t closed = s.lines_ok + s.empty_lines + s.resync + s.garbage + s.field_count +
                               s.non_numeric + s.out_of_range + s.overlong;
  // An overlong line is counted when it overflows, possibly before its line end arrives.
  if (closed < line_ends || closed > line_ends + 1) return "line accounting does not add up";
  if (whole.partialBytes() > format.max_line_bytes) return "partial line exceeds its bound";

  // 3. Every reading is plausible and survives formatLine -> parseLine unchanged.
  for (const AeReading& r : whole_out) {
    const FieldLimits& lim = format.limits;
    const bool ok = r.ntotal >= 1 && r.ntotal <= lim.max_ntotal && r.dly_samples >= 0 &&
                    r.dly_samples <= lim.max_dly_samples && r.tc >= 0 && r.tc <= lim.max_tc &&
                    ((r.es >= 1 && r.es <= r.ntotal) || (r.es == 0 && r.tc == 0));
    if (!ok) return "a reading outside the limits was returned";
    std::string line = formatLine(r, format);
    if (line.empty() || line.back() != '\n') return "formatLine did not end the line";
    line.pop_back();
    const LineResult back = parseLine(line, format);
    if (!back.reading || !sameReading(*back.reading, r)) return "formatLine/parseLine round trip";
  }

  // 4. Messages stay printable whatever the input was.
  for (const char c : whole.lastRejection()) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7F) return "lastRejection() contains a non-printable byte";
  }
  return "";
}

}  // namespace aecal::serial_ae::fuzz
