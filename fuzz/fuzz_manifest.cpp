// libFuzzer target: parse_manifest on arbitrary bytes written as campaign.toml.
// The run files the seed corpus names exist (empty) beside it, so the fuzzer
// gets past the "missing file" check into the run and section validation.
#include <cstdint>
#include <fstream>

#include "core/error.h"
#include "fuzz_support.h"
#include "io/manifest.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  for (const char* name : {"run_0mA.csv", "run_100mA.csv", "run.csv", "a.csv", "b.csv",
                           "0A4Hz.mat", "1A4Hz.mat", "raw_sine_ME10mm2Hz.txt",
                           "raw_sine_ME2mm5Hz.txt", "white_noise.csv"})
    std::ofstream(mrid::fuzz::scratch_dir() / name) << "";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = mrid::fuzz::write_input("campaign.toml", data, size);
  try {
    (void)mrid::parse_manifest(file);
  } catch (const mrid::Error&) {
  }
  return 0;
}
