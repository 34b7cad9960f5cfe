// Synthetic white-noise tests with a current channel (`mrid synth --model
// NAME --white-noise`): band-limited random displacement, a driver command
// switching at random between current levels from 0 to a maximum, the coil
// current lagging it (u̇ = −η(u − i)), the force from a family's
// current-dependent truth, the bench's noise. Known truth for the fit of
// time-varying currents (fit/family_fit.h) and `mrid validate` on a
// held-out window.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>

#include "model/family/family.h"
#include "model/synth.h"

namespace mrid {

struct WhiteNoiseOptions {
  double sample_rate_hz = 3000.0;
  double duration_s = 20.0;
  double band_hz = 50.0;           // displacement content 0.2 … band_hz, flat
  double rms_mm = 1.0;             // displacement RMS
  double current_max_a = 1.0;      // the command switches among `levels` levels 0 … max
  int levels = 5;                  // ≥ 2 (2: on/off, as Spencer et al. 1997)
  double dwell_min_s = 0.02, dwell_max_s = 0.15;  // time at a level, uniform
  double eta_per_s = 190.0;        // the coil's lag (Spencer et al. 1997: 190 1/s)
  double command_a_per_volt = 0.5; // the driver's gain: the record holds its command in volts
  double fit_until_s = 10.0;       // campaign.toml fits [0, this), validate.toml scores the rest
};

struct WhiteNoiseRun {
  Eigen::VectorXd t_s, x_mm, v_mm_s, command_a, coil_a, force_n;  // noise-free truth
};

// The truth of one record (the force computed on an 8× finer path, so it does
// not share the fitter's discretisation). `seed` draws the displacement
// phases and the current switching.
WhiteNoiseRun white_noise_truth(const FamilyModel& truth, const WhiteNoiseOptions& options,
                                std::uint64_t seed);

// dir/white-noise.csv (time_s, C1V, C2V, command_v), dir/campaign.toml
// (the fit window), dir/validate.toml (the held-out window) and
// dir/truth.json. Atomic files.
void write_white_noise_campaign(const FamilyModel& truth, const WhiteNoiseOptions& options,
                                const SynthOptions& noise, const std::filesystem::path& dir);

}  // namespace mrid
