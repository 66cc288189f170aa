// Replays the committed libFuzzer seed corpus through the same property checks the fuzzer
// uses, so every build (gcc included, without libFuzzer) checks them.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <catch2/catch.hpp>

#include "fuzz/line_parser_invariants.hpp"

TEST_CASE("the parser's fuzz properties hold on the seed corpus", "[serial_ae][fuzz]") {
  const std::filesystem::path dir = AECAL_AE_FUZZ_CORPUS_DIR;
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    INFO(entry.path().filename().string());
    CHECK(aecal::serial_ae::fuzz::checkInvariants(
              reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()) == "");
    ++files;
  }
  CHECK(files >= 5);
}

TEST_CASE("the fuzz property checker detects what it claims to", "[serial_ae][fuzz]") {
  // A corpus file whose stream holds valid lines must produce readings; checked here so the
  // property run above is not vacuous.
  const std::string input = std::string("\x00\x03", 2) + "128,1043,64,87\n";
  aecal::serial_ae::LineParser parser(aecal::serial_ae::fuzz::formatFromSelector(0, 3));
  std::vector<aecal::AeReading> out;
  parser.feed(std::string_view(input).substr(2), out);
  CHECK(out.size() == 1);
}
