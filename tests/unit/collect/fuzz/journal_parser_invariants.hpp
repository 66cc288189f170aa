#pragma once
/// Properties the journal parser (aecal/collect/journal.hpp, parseJournal) must keep on
/// arbitrary bytes, shared by the libFuzzer target (fuzz_journal_parser.cpp) and the corpus
/// replay test (test_journal_fuzz_corpus.cpp):
///   1. parseJournal returns or throws aecal::ParseError, nothing else (no JSON library
///      exception, no "internal error" a user would meet on --resume);
///   2. a ParseError names the journal and a line of it (1 .. lines + 1), and a column inside
///      that line when it gives one;
///   3. what parses has a header, at most one observation per line, and gives a data set.

#include <cstdint>
#include <exception>
#include <string>
#include <string_view>

#include "aecal/collect/journal.hpp"
#include "aecal/core/error.hpp"

namespace aecal::collect::fuzz {

/// Empty string when every property holds, otherwise the violated one.
inline std::string checkJournalInvariants(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t lines = 1;
  for (const char ch : text) lines += ch == '\n' ? 1 : 0;
  try {
    const JournalContents c = parseJournal(text, "in.jsonl");
    if (c.header.is_null()) return "parsed without a header";
    if (c.observations.size() + 1 > lines) return "more observations than lines";
    const Dataset d = datasetFromJournal(c, "in.jsonl");
    if (d.observations.size() != c.observations.size()) return "data set lost observations";
  } catch (const ParseError& e) {
    if (e.file() != "in.jsonl") return "ParseError names an unknown file: " + e.file();
    if (e.line() < 1 || e.line() > lines)
      return "ParseError line outside the journal: " + std::string(e.what());
    if (e.column() > 0) {
      std::size_t start = 0;
      for (std::size_t l = 1; l < e.line(); ++l) start = text.find('\n', start) + 1;
      std::size_t end = text.find('\n', start);
      if (end == std::string_view::npos) end = text.size();
      if (e.column() > end - start + 1)
        return "ParseError column outside its line: " + std::string(e.what());
    }
  } catch (const std::exception& e) {
    return std::string("unexpected exception: ") + e.what();
  }
  return {};
}

}  // namespace aecal::collect::fuzz
