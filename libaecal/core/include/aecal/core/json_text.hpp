#pragma once
/// \file
/// Checks every aecal JSON reader makes on the text before parsing it (docs/formats.md
/// "Errors"): nesting at most kMaxJsonDepth deep, and no key twice in one object. One linear
/// pass with an explicit stack (no recursion on the input's depth), so a hostile file nested
/// 200 000 deep is an error at its line and column, not a stack overflow.
///
/// Syntax is not this check's business: on text that is not JSON it stops quietly at the
/// first thing it does not understand, and the parser that runs next reports the syntax error.
///
/// Header-only, so that io and collect (the journal) share it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "aecal/core/error.hpp"

namespace aecal {

/// The deepest nesting of arrays and objects a JSON input may have. aecal's own files nest at
/// most 5 deep (a journal header's context); 64 leaves room for any hand-written extra.
inline constexpr std::size_t kMaxJsonDepth = 64;

namespace detail {

inline void appendUtf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

inline bool hex4(std::string_view t, std::size_t i, std::uint32_t* v) {
  if (i + 4 > t.size()) return false;
  *v = 0;
  for (std::size_t k = i; k < i + 4; ++k) {
    const char c = t[k];
    std::uint32_t d = 0;
    if (c >= '0' && c <= '9') {
      d = static_cast<std::uint32_t>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      d = static_cast<std::uint32_t>(c - 'a' + 10);
    } else if (c >= 'A' && c <= 'F') {
      d = static_cast<std::uint32_t>(c - 'A' + 10);
    } else {
      return false;
    }
    *v = *v * 16 + d;
  }
  return true;
}

/// Reads the string at t[i] == '"' into `out` (decoded when `out`); the index after it, or
/// npos when it is not a valid string.
inline std::size_t jsonString(std::string_view t, std::size_t i, std::string* out) {
  for (++i; i < t.size(); ++i) {
    const char ch = t[i];
    if (ch == '"') return i + 1;
    if (ch != '\\') {
      if (out) *out += ch;
      continue;
    }
    if (++i >= t.size()) return std::string_view::npos;
    const char e = t[i];
    char simple = 0;
    switch (e) {
      case '"':
        simple = '"';
        break;
      case '\\':
        simple = '\\';
        break;
      case '/':
        simple = '/';
        break;
      case 'b':
        simple = '\b';
        break;
      case 'f':
        simple = '\f';
        break;
      case 'n':
        simple = '\n';
        break;
      case 'r':
        simple = '\r';
        break;
      case 't':
        simple = '\t';
        break;
      case 'u':
        break;
      default:
        return std::string_view::npos;
    }
    if (simple) {
      if (out) *out += simple;
      continue;
    }
    std::uint32_t cp = 0;
    if (!hex4(t, i + 1, &cp)) return std::string_view::npos;
    i += 4;
    if (cp >= 0xD800 && cp < 0xDC00) {  // a high surrogate: the low one must follow
      std::uint32_t lo = 0;
      if (i + 2 >= t.size() || t[i + 1] != '\\' || t[i + 2] != 'u' || !hex4(t, i + 3, &lo) ||
          lo < 0xDC00 || lo > 0xDFFF)
        return std::string_view::npos;
      cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
      i += 6;
    }
    if (out) appendUtf8(*out, cp);
  }
  return std::string_view::npos;
}

/// 1-based line and column of `offset`, counting lines from `first_line`.
inline std::pair<std::size_t, std::size_t> jsonTextPosition(std::string_view t, std::size_t offset,
                                                            std::size_t first_line) {
  std::size_t line = first_line, column = 1;
  for (std::size_t i = 0; i < offset && i < t.size(); ++i) {
    if (t[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

}  // namespace detail

/// Throws ParseError(`name`, line, column, ...) at the first bracket nested deeper than
/// kMaxJsonDepth, or at the second occurrence of a key in one object (keys compared after
/// decoding escapes, so "a" and "\u0061" are the same key). `first_line` is the line number
/// of the text's first line (a journal checks one line at a time).
inline void checkJsonText(std::string_view t, const std::string& name, std::size_t first_line = 1) {
  // Frames are reused (cleared, not freed) so a data set of 10^6 observation objects costs no
  // allocation per object; a key list is searched linearly up to kLinear keys, then hashed.
  constexpr std::size_t kLinear = 16;
  struct Frame {
    bool object = false;
    std::vector<std::pair<std::string, std::size_t>> few;  // key, offset of its first occurrence
    std::unordered_map<std::string, std::size_t> many;
  };
  std::vector<Frame> frames;
  std::size_t depth = 0;
  const auto fail = [&](std::size_t at, const std::string& what) {
    const auto [line, column] = detail::jsonTextPosition(t, at, first_line);
    throw ParseError(name, line, column, what);
  };
  const auto firstSeen = [&](Frame& f, const std::string& k, std::size_t at) -> std::size_t {
    for (const auto& [seen, offset] : f.few)
      if (seen == k) return offset;
    if (f.few.size() < kLinear) {
      f.few.emplace_back(k, at);
      return std::string_view::npos;
    }
    const auto [it, inserted] = f.many.emplace(k, at);
    return inserted ? std::string_view::npos : it->second;
  };
  std::string key;
  bool expect_key = false;  // inside an object, after '{' or ','
  for (std::size_t i = 0; i < t.size();) {
    const char ch = t[i];
    if (ch == ' ' || ch == '\t' || ch == '\n' || ch == '\r' || ch == ':') {
      ++i;
    } else if (ch == '{' || ch == '[') {
      if (depth >= kMaxJsonDepth) {
        fail(i, "arrays and objects nested more than " + std::to_string(kMaxJsonDepth) +
                    " deep; no aecal file nests so deep (docs/formats.md \"Errors\"): this is "
                    "not an aecal file, or it is damaged");
      }
      if (frames.size() <= depth) frames.emplace_back();
      Frame& f = frames[depth++];
      f.object = ch == '{';
      f.few.clear();
      f.many.clear();
      expect_key = f.object;
      ++i;
    } else if (ch == '}' || ch == ']') {
      if (depth == 0) return;
      --depth;
      expect_key = false;
      ++i;
    } else if (ch == ',') {
      expect_key = depth > 0 && frames[depth - 1].object;
      ++i;
    } else if (ch == '"') {
      const std::size_t start = i;
      key.clear();
      i = detail::jsonString(t, i, expect_key ? &key : nullptr);
      if (i == std::string_view::npos) return;
      if (expect_key) {
        const std::size_t first = firstSeen(frames[depth - 1], key, start);
        if (first != std::string_view::npos) {
          const auto [l, c] = detail::jsonTextPosition(t, first, first_line);
          if (key.size() > 40) key = key.substr(0, 37) + "...";
          fail(start, "key \"" + key + "\" appears twice in one object (first at line " +
                          std::to_string(l) + ", column " + std::to_string(c) +
                          "); keys must be unique (docs/formats.md \"Errors\"): delete one");
        }
        expect_key = false;
      }
    } else {
      // A number, true, false or null; anything else is for the parser to report.
      if (expect_key) return;
      while (i < t.size() && t[i] != ',' && t[i] != '}' && t[i] != ']' && t[i] != ' ' &&
             t[i] != '\n' && t[i] != '\r' && t[i] != '\t' && t[i] != '"' && t[i] != '{' &&
             t[i] != '[')
        ++i;
    }
  }
}

}  // namespace aecal
