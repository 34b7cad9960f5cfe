// libFuzzer target: list_mat_variables and read_mat_vector on arbitrary bytes
// (v4, v5 and v7.3/HDF5 inputs all go through matio). mrid::Error is expected;
// anything else is a finding.
#include <cstdint>

#include "core/error.h"
#include "fuzz_support.h"
#include "io/mat.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = mrid::fuzz::write_input("input.mat", data, size);
  try {
    const auto names = mrid::list_mat_variables(file);
    // The bench's variable names first (the path mrid fit takes), then
    // whatever else the file claims to hold; a few are enough for coverage.
    for (const char* name : {"C1V", "C2V"}) {
      try {
        (void)mrid::read_mat_vector(file, name);
      } catch (const mrid::Error&) {
      }
    }
    for (size_t i = 0; i < names.size() && i < 4; ++i) {
      try {
        (void)mrid::read_mat_vector(file, names[i]);
      } catch (const mrid::Error&) {
      }
    }
  } catch (const mrid::Error&) {
  }
  return 0;
}
