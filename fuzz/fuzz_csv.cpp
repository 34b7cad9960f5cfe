// libFuzzer target: read_csv on arbitrary bytes. mrid::Error is the expected
// outcome for bad input; any other exception, crash or sanitizer report is a finding.
#include <cstdint>

#include "core/error.h"
#include "fuzz_support.h"
#include "io/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = mrid::fuzz::write_input("input.csv", data, size);
  try {
    const mrid::CsvTable table = mrid::read_csv(file);
    // Exercise the lookup path too: every header name, plus one that is absent.
    for (const std::string& name : table.header) (void)table.column(name, file);
    (void)table.column("\x01 not a column", file);
  } catch (const mrid::Error&) {
  }
  return 0;
}
