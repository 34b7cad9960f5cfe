// libFuzzer targets for the .mat loaders, on arbitrary bytes. v5/v7 inputs
// reach mrid's own reader (io/mat_v5.h), v7.3/HDF5 inputs matio; mrid::Error
// is expected; anything else is a finding.
//
// fuzz_mat: the readers as mrid runs them, matio in a child process. A crash
//   inside matio or HDF5 must come back as an mrid::Error naming the file.
//   libFuzzer cannot see the child's coverage, so scripts/fuzz also feeds it
//   the corpus and findings of the next target.
// fuzz_mat_in_process (built with MRID_FUZZ_MAT_IN_PROCESS): the same calls
//   with matio in this process (MRID_MAT_IN_PROCESS=1), so the fuzzer sees
//   matio's and HDF5's coverage and explores deep into them. Its findings are
//   bugs in those libraries, which fuzz_mat then has to contain.
#include <cstdint>
#include <cstdlib>

#include "core/error.h"
#include "fuzz_support.h"
#include "io/mat.h"

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
#ifdef MRID_FUZZ_MAT_IN_PROCESS
  ::setenv("MRID_MAT_IN_PROCESS", "1", 1);
#else
  ::unsetenv("MRID_MAT_IN_PROCESS");
#endif
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = mrid::fuzz::write_input("input.mat", data, size);
  try {
    const auto names = mrid::list_mat_variables(file);
    // The bench's variable names first (the path mrid fit takes), then
    // whatever else the file claims to hold; a few are enough for coverage.
    try {
      (void)mrid::read_mat_vectors({{file, {"C1V", "C2V"}}});
    } catch (const mrid::Error&) {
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
