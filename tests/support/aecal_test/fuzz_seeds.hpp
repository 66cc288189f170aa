#pragma once
// The fuzz targets' seeds replayed by the gcc build (docs/testing.md "Fuzzing"): each seed and
// every prefix of it (a plausible damaged file) must satisfy the target's properties.
#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <catch2/catch.hpp>

namespace aecal::test {

/// Calls `check(bytes)` (returning "" when the properties hold, else what failed) on every
/// seed in `dir`, whole and at ~100 prefix lengths; returns the number of seeds.
template <class Check>
std::size_t checkSeedPrefixes(const std::filesystem::path& dir, Check check) {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    INFO(entry.path().filename().string());
    const std::size_t step = std::max<std::size_t>(1, bytes.size() / 97);
    for (std::size_t n = 0; n <= bytes.size(); n += step) {
      INFO("prefix " << n);
      REQUIRE(check(bytes.substr(0, n)) == "");
    }
    REQUIRE(check(bytes) == "");
    ++files;
  }
  return files;
}

}  // namespace aecal::test
