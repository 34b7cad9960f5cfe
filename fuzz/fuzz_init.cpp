// libFuzzer target: `mrid init`'s readers (header detection, events, the
// stated rate) on arbitrary bytes, and the manifest it composes. mrid::Error
// is the expected outcome for bad input; a composed manifest that does not
// parse back is a finding (abort), as is any other exception or crash.
#include <cstdint>
#include <cstdlib>
#include <fstream>

#include "core/error.h"
#include "fuzz_support.h"
#include "io/campaign_init.h"
#include "io/manifest.h"

namespace {

void compose_and_parse_back(mrid::InitOptions options) {
  mrid::InitResult result;
  try {
    result = mrid::compose_campaign(options);
  } catch (const mrid::Error&) {
    return;
  }
  {
    std::ofstream out(options.manifest, std::ios::trunc);
    out << result.manifest_text;
    if (!out.flush()) std::abort();
  }
  try {
    (void)mrid::parse_manifest(options.manifest);
  } catch (const mrid::Error&) {
    std::abort();  // init wrote a manifest mrid itself refuses
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto file = mrid::fuzz::write_input("input.txt", data, size);
  mrid::InitOptions options;
  options.inputs = {file};
  options.manifest = file.parent_path() / "campaign.toml";
  // The header found by itself: refused naming what it found, or composed.
  compose_and_parse_back(options);
  // The DAQ export's channel names, with one current or five.
  options.displacement = "CHANNEL0";
  options.force = "CHANNEL1";
  options.sample_rate_hz = size % 2 ? std::optional<double>(1000.0) : std::nullopt;
  options.currents = size % 3 ? std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0} : std::vector<double>{0.5};
  compose_and_parse_back(options);
  return 0;
}
