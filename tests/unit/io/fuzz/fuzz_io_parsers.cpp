/// libFuzzer target for every aecal::io parser (CSV + sidecar, JSON data set, result,
/// protocol): the properties in io_parser_invariants.hpp must hold for any bytes, and nothing
/// may crash, leak or hit undefined behaviour under ASan/UBSan.
#include <cstdio>
#include <cstdlib>

#include "io_parser_invariants.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string violation = aecal::io::fuzz::checkInvariants(data, size);
  if (!violation.empty()) {
    std::fprintf(stderr, "aecal::io parser property violated: %s\n", violation.c_str());
    std::abort();
  }
  return 0;
}
