/// libFuzzer target for the teach-file parser: the properties in teach_parser_invariants.hpp
/// must hold for any bytes, and nothing may crash, leak or hit undefined behaviour under
/// ASan/UBSan.
#include <cstdio>
#include <cstdlib>

#include "teach_parser_invariants.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string violation = aecal::io::fuzz::checkTeachInvariants(data, size);
  if (!violation.empty()) {
    std::fprintf(stderr, "aecal::io teach parser property violated: %s\n", violation.c_str());
    std::abort();
  }
  return 0;
}
