// Replays the journal parser's committed fuzz seeds (and every prefix of each: a journal cut at
// any byte) through the fuzzer's property checks, so every build (gcc included, without
// libFuzzer) checks them; and shows the checks can fail.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <catch2/catch.hpp>

#include "aecal_test/fuzz_seeds.hpp"
#include "fuzz/journal_parser_invariants.hpp"

namespace {
std::string check(const std::string& bytes) {
  return aecal::collect::fuzz::checkJournalInvariants(
      reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}
}  // namespace

TEST_CASE("journal fuzz properties hold on the seeds and all their prefixes", "[collect][fuzz]") {
  CHECK(aecal::test::checkSeedPrefixes(AECAL_JOURNAL_FUZZ_CORPUS_DIR, check) >= 4);
}

TEST_CASE("journal fuzz seeds: a good one parses, a damaged one fails at its line",
          "[collect][fuzz]") {
  const auto read = [](const char* name) {
    std::ifstream in(std::filesystem::path(AECAL_JOURNAL_FUZZ_CORPUS_DIR) / name, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string good = read("journal_complete");
  CHECK(aecal::collect::parseJournal(good, "j").observations.size() > 0);
  try {
    (void)aecal::collect::parseJournal(read("journal_duplicate_key"), "j");
    FAIL("a repeated key was accepted");
  } catch (const aecal::ParseError& e) {
    CHECK(e.line() == 3);
    CHECK(std::string(e.what()).find("appears twice") != std::string::npos);
  }
}
