#pragma once
/// Properties the teach-file parser (aecal/io/teach_io.hpp) must keep on arbitrary bytes,
/// shared by the libFuzzer target (fuzz_teach_parser.cpp) and the corpus replay test
/// (test_fuzz_corpus.cpp):
///   1. parseTeach returns or throws aecal::ParseError, nothing else;
///   2. a ParseError names the input and a line/column inside it (or 0 = unknown);
///   3. what parses is writable, and the written text reads back to the same poses and probe
///      (bit for bit; base_up, a unit vector normalised again on reading, within 1e-15: a few
///      ulp of a unit vector's entries).

#include <cstdint>
#include <exception>
#include <string>
#include <string_view>

#include "aecal/core/error.hpp"
#include "aecal/io/teach_io.hpp"
#include "io_parser_invariants.hpp"

namespace aecal::io::fuzz {

/// Empty string when every property holds, otherwise the violated one.
inline std::string checkTeachInvariants(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const TeachFile t = parseTeach(text, "in.teach.json");
    const TeachFile u = parseTeach(teachToJsonText(t), "again");
    if (u.base_T_tool_O.matrix() != t.base_T_tool_O.matrix() || u.base_t_Px != t.base_t_Px ||
        u.base_t_Py != t.base_t_Py || u.tool_t_image_offset != t.tool_t_image_offset ||
        (u.base_up - t.base_up).cwiseAbs().maxCoeff() > 1e-15 || u.robot != t.robot ||
        u.probe.has_value() != t.probe.has_value())
      return "teach file not lossless";
    if (t.probe && (u.probe->element_count != t.probe->element_count ||
                    u.probe->aperture_mm != t.probe->aperture_mm ||
                    u.probe->sampling_rate_hz != t.probe->sampling_rate_hz ||
                    u.probe->depth_mm != t.probe->depth_mm))
      return "teach file probe not lossless";
  } catch (const ParseError& e) {
    if (e.file() != "in.teach.json") return "ParseError names an unknown file: " + e.file();
    if (!insideText(text, e.line(), e.column()))
      return "ParseError location outside the text: " + std::string(e.what());
  } catch (const std::exception& e) {
    return std::string("unexpected exception: ") + e.what();
  }
  return {};
}

}  // namespace aecal::io::fuzz
