#pragma once
/// \file
/// What an observation tag may be: the rule both data-set formats (docs/formats.md), protocol
/// labels (which become tags) and the collection journal share. A tag is non-empty UTF-8
/// without ',', ';', '"' or line breaks (the CSV's tag column separates tags with ';') and
/// without a leading or trailing space.

#include <cstdint>
#include <string>
#include <string_view>

namespace aecal {

/// True when `s` is well-formed UTF-8 (no overlong forms, surrogates or values > U+10FFFF).
inline bool isValidUtf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      n = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return false;
    }
    for (std::size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return false;
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3F);
    }
    // Overlong forms, surrogates and values past U+10FFFF are not UTF-8.
    static constexpr std::uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += n + 1;
  }
  return true;
}

/// Empty when `tag` can be stored in both data-set formats; otherwise why not, in words.
inline std::string tagProblem(const std::string& tag) {
  if (tag.empty()) return "a tag may not be empty";
  if (!isValidUtf8(tag)) return "a tag must be valid UTF-8";
  for (char ch : tag) {
    if (ch == ',' || ch == ';' || ch == '"' || ch == '\n' || ch == '\r') {
      const std::string shown = ch == '\n' ? "\\n" : ch == '\r' ? "\\r" : std::string(1, ch);
      return "tag '" + tag + "' contains '" + shown +
             "'; tags may not contain ',', ';', '\"' or line breaks";
    }
  }
  if (tag.front() == ' ' || tag.back() == ' ') {
    return "tag '" + tag + "' starts or ends with a space";
  }
  return {};
}

}  // namespace aecal
