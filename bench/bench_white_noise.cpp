// White-noise tests with a current channel (issue 13's targets): for each
// family named, a synthetic record (3 kHz, 0–50 Hz displacement, command
// switching among 5 levels, coil lag η = 190 1/s, the bench's noise) fitted on
// its first 12.3 s (37 000 samples) and predicting the next 10 s. Prints the
// fit's wall time, η against the truth and the held-out error.
// `spencer1997` is the Spencer family at the published parameters (Spencer
// et al. 1997, Table 1, in mm and mrid's gauge: a sharp z transition,
// A = 47 /mm) with its test's on/off command (0 / 2.25 V), 4 mm RMS.
// (MRID_BENCH_KEEP=1 keeps the campaigns.)
// Usage: bench_white_noise [--threads N] [FAMILY | spencer1997 …]
//        (default: boucwen spencer spencer1997)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "fit/pipeline.h"
#include "fit/validate.h"
#include "synthetic/family_synth.h"
#include "synthetic/white_noise.h"

using namespace mrid;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  int threads = 0;
  std::vector<std::string> families;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else families.push_back(a);
  }
  if (families.empty()) families = {"boucwen", "spencer", "spencer1997"};
  const fs::path root = fs::temp_directory_path() / ("mrid_bench_white_noise_" + std::to_string(::getpid()));
  std::printf("%-14s %8s %8s %10s %8s %12s %10s\n", "family", "samples", "fit s", "eta 1/s", "eta err%",
              "held-out %pk", "iterations");
  for (const std::string& name : families) {
    const bool published = name == "spencer1997";
    const Family* f = find_family(published ? "spencer" : name);
    if (!f) {
      std::fprintf(stderr, "bench_white_noise: no family '%s' (%s)\n", name.c_str(), family_names().c_str());
      return 2;
    }
    WhiteNoiseOptions wn;
    wn.duration_s = 22.3;
    wn.fit_until_s = 12.3;
    FamilyModel truth = default_family_truth(*f);
    if (published) {
      const double zsat = std::sqrt(301.0 / (2 * 363e-2));  // mm: z = z_sat·ζ
      truth.coefficients = {{std::log(301.0 / zsat)}, {0.0}, {14.0 * zsat, 69.5 * zsat}, {2.1, 0.35},
                            {28.3, 0.295}, {4.69}, {0.5}, {-71.5}};
      wn.levels = 2;
      wn.current_max_a = 2.25;
      wn.command_a_per_volt = 1.0;
      wn.rms_mm = 4.0;
    }
    const fs::path dir = root / name;
    write_white_noise_campaign(truth, wn, SynthOptions{}, dir);
    CampaignSettings cli;
    cli.threads = threads;
    const Campaign campaign = load_campaign(dir / "campaign.toml");
    const auto t0 = std::chrono::steady_clock::now();
    const FitRecord record = fit_campaign_record(campaign, cli, "bench");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const FamilyJointFit& joint = record.family->joint;
    const ValidationSummary held = validate_campaign(joint, load_campaign(dir / "validate.toml"), cli);
    std::printf("%-14s %8ld %8.2f %10.2f %8.2f %12.3f %10d\n", name.c_str(), record.family->varying[0].span_count,
                seconds, joint.eta_per_s, 100 * (joint.eta_per_s / wn.eta_per_s - 1),
                100 * held.runs[0].scores.nrmse, joint.iterations);
  }
  if (std::getenv("MRID_BENCH_KEEP")) std::printf("campaigns kept in %s\n", root.c_str());
  else fs::remove_all(root);
  return 0;
}
