/// libFuzzer target for the collection journal's parser (what `aecal collect --resume` reads):
/// the properties in journal_parser_invariants.hpp must hold for any bytes, and nothing may
/// crash, leak or hit undefined behaviour under ASan/UBSan.
#include <cstdio>
#include <cstdlib>

#include "journal_parser_invariants.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string violation = aecal::collect::fuzz::checkJournalInvariants(data, size);
  if (!violation.empty()) {
    std::fprintf(stderr, "aecal::collect journal parser property violated: %s\n",
                 violation.c_str());
    std::abort();
  }
  return 0;
}
