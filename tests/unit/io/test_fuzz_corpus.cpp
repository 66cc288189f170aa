// Replays the committed fuzz seed corpus through the fuzzer's property checks, so every build
// (gcc included, without libFuzzer) checks them; and shows the checks can fail.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal_test/fuzz_seeds.hpp"
#include "fuzz/io_parser_invariants.hpp"
#include "fuzz/teach_parser_invariants.hpp"

namespace {
std::string check(const std::string& bytes) {
  return aecal::io::fuzz::checkInvariants(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                          bytes.size());
}
}  // namespace

TEST_CASE("io fuzz properties hold on the seed corpus", "[io][fuzz]") {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(AECAL_IO_FUZZ_CORPUS_DIR)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    INFO(entry.path().filename().string());
    CHECK(check(bytes) == "");
    ++files;
  }
  CHECK(files >= 8);
}

TEST_CASE("io fuzz properties on truncations of the seeds", "[io][fuzz]") {
  // Every prefix of a seed is a plausible damaged file: properties must hold for all of them.
  CHECK(aecal::test::checkSeedPrefixes(AECAL_IO_FUZZ_CORPUS_DIR, check) >= 8);
}

TEST_CASE("io fuzz location check is not vacuous", "[io][fuzz]") {
  CHECK(aecal::io::fuzz::insideText("ab\ncd", 2, 3));
  CHECK(!aecal::io::fuzz::insideText("ab\ncd", 2, 4));
  CHECK(!aecal::io::fuzz::insideText("ab\ncd", 3, 1));
  CHECK(aecal::io::fuzz::insideText("", 0, 0));
  CHECK(!aecal::io::fuzz::insideText("", 0, 2));
}

TEST_CASE("teach fuzz properties hold on the seeds and all their prefixes", "[io][fuzz]") {
  const auto teach = [](const std::string& bytes) {
    return aecal::io::fuzz::checkTeachInvariants(
        reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  };
  CHECK(aecal::test::checkSeedPrefixes(AECAL_IO_TEACH_FUZZ_CORPUS_DIR, teach) >= 4);
}
