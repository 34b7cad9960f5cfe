// White-noise tests with a current channel, against their targets: for each
// family named, a synthetic record (3 kHz, 0–50 Hz displacement, command
// switching among 5 levels, coil lag η = 190 1/s, the bench's noise) fitted on
// its first 12.3 s (37 000 samples) and predicting the next 10 s. Prints the
// fit's wall time, η against the truth and the held-out error.
// `spencer1997` is the Spencer family at the published parameters (Spencer
// et al. 1997, Table 1, in mm and mrid's gauge: a sharp z transition,
// A = 47 /mm) with its test's on/off command (0 / 2.25 V), 4 mm RMS.
// --seeds N repeats each family's record with seeds 1 … N (displacement,
// current and noise drawn anew) and prints every parameter's error at the
// record's highest current level, then their mean and spread over the
// seeds: one record's error is one draw of the noise, and only the spread
// says whether it is a bias.
// (MRID_BENCH_KEEP=1 keeps the campaigns.)
// Usage: bench_white_noise [--threads N] [--seeds N] [FAMILY | spencer1997 …]
//        (default: boucwen spencer spencer1997)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/heap.h"
#include "fit/pipeline.h"
#include "fit/validate.h"
#include "report/truth_compare.h"
#include "synthetic/family_synth.h"
#include "synthetic/white_noise.h"

using namespace mrid;
namespace fs = std::filesystem;

// Each parameter's error at the highest level over the seeds: each seed's,
// then mean and standard deviation (a parameter whose truth is 0: the
// absolute error instead of %).
static void print_spread(const Family& f, const std::vector<std::vector<double>>& errors) {
  const auto& specs = f.parameters();
  std::printf("  errors at the highest level, %% of the truth (abs. where the truth is 0):\n  %-6s", "seed");
  for (const auto& p : specs) std::printf(" %9s", p.name.c_str());
  std::printf("\n");
  for (std::size_t s = 0; s < errors.size(); ++s) {
    std::printf("  %-6zu", s + 1);
    for (double e : errors[s]) std::printf(" %+9.2f", e);
    std::printf("\n");
  }
  for (const char* row : {"mean", "sd"}) {
    std::printf("  %-6s", row);
    for (std::size_t k = 0; k < specs.size(); ++k) {
      double mean = 0, sq = 0;
      for (const auto& e : errors) mean += e[k] / static_cast<double>(errors.size());
      for (const auto& e : errors) sq += (e[k] - mean) * (e[k] - mean);
      const double sd = errors.size() > 1 ? std::sqrt(sq / static_cast<double>(errors.size() - 1)) : 0.0;
      std::printf(" %9.2f", row[0] == 'm' ? mean : sd);
    }
    std::printf("\n");
  }
}

int main(int argc, char** argv) {
  mrid::prepare_heap();  // as mrid's main: the heap the commands run with
  int threads = 0, seeds = 1;
  std::vector<std::string> families;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--seeds" && i + 1 < argc) seeds = std::max(1, std::atoi(argv[++i]));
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
    std::vector<std::vector<double>> errors;  // per seed, per parameter: % of the truth
    for (int seed = 1; seed <= seeds; ++seed) {
      const fs::path dir = root / (name + "-" + std::to_string(seed));
      SynthOptions synth;
      synth.seed = static_cast<std::uint64_t>(seed);
      // 4 mm RMS peaks near ±16 mm: a 2 mm/V LVDT keeps them inside the ±10 V ADC.
      if (published) synth.mm_per_volt = 2.0;
      write_white_noise_campaign(truth, wn, synth, dir);
      CampaignSettings cli;
      cli.threads = threads;
      const Campaign campaign = load_campaign(dir / "campaign.toml");
      const auto t0 = std::chrono::steady_clock::now();
      const FitRecord record = fit_campaign_record(campaign, cli, "bench");
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const FamilyJointFit& joint = record.family->joint;
      const ValidationSummary held = validate_campaign(joint, load_campaign(dir / "validate.toml"), cli);
      std::printf("%-14s %8ld %8.2f %10.2f %8.2f %12.3f %10d\n",
                  (seeds > 1 ? name + " #" + std::to_string(seed) : name).c_str(),
                  record.family->varying[0].span_count, seconds, joint.eta_per_s,
                  100 * (joint.eta_per_s / wn.eta_per_s - 1), 100 * held.runs[0].scores.nrmse, joint.iterations);
      if (seeds > 1) {  // as `mrid compare` scores it, at the truth's highest level
        const WhiteNoiseFidelity fidelity =
            compare_with_white_noise_truth(record, *read_white_noise_truth(dir / "truth.json"), std::nullopt);
        const WhiteNoiseFidelity::Level& top = fidelity.levels.back();
        std::vector<double> e;
        for (std::size_t k = 0; k < top.error.size(); ++k)
          e.push_back(top.truth[k] != 0.0 ? 100 * top.error[k] : top.error[k]);
        errors.push_back(e);
      }
    }
    if (!errors.empty()) print_spread(*f, errors);
  }
  if (std::getenv("MRID_BENCH_KEEP")) std::printf("campaigns kept in %s\n", root.c_str());
  else fs::remove_all(root);
  return 0;
}
