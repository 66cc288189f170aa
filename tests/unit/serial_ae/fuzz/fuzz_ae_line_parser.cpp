/// libFuzzer target for the AE board's line parser: any bytes, any format, any cut of the
/// stream must keep the properties in line_parser_invariants.hpp (and never crash, leak or hit
/// undefined behaviour under ASan/UBSan).
#include <cstdio>
#include <cstdlib>

#include "line_parser_invariants.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string violation = aecal::serial_ae::fuzz::checkInvariants(data, size);
  if (!violation.empty()) {
    std::fprintf(stderr, "AE line parser property violated: %s\n", violation.c_str());
    std::abort();
  }
  return 0;
}
