// Synthetic bench campaigns with a known Bouc-Wen truth, for tests, fixtures
// and `mrid synth`. The truth force comes from the CVODE reference integrator
// (model/cvode.h), independent of the path integrator the fits use. The noise
// model imitates the bench of thesis chapter 3.1: load-cell white noise plus
// mains hum, LVDT white noise, and a 16-bit ADC over ±10 V.
//
// Everything is returned in memory (the model stage cannot write files);
// report/synth_writer.h writes campaign folders. Output is deterministic: the
// same options (including the seed) give bit-identical runs on a given
// toolchain, and the random numbers come from std::mt19937_64 with a
// hand-written Box–Muller transform, so they do not depend on the standard
// library's std::normal_distribution.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "model/boucwen/boucwen.h"

namespace mrid {

// The parameters a synthetic campaign is generated from. Shape parameters and
// c0, f0 are shared by all currents; α(I) and k0(I) are polynomials in the
// coil current, coefficients in ascending powers (c[0] + c[1]·I + c[2]·I² …).
// Defaults: the thesis's shared values at 1.0 A and its eq. 3.4 / 3.5 cubics.
struct SynthTruth {
  double gamma = 2.0915;   // [mm^-2]
  double beta = -0.4165;   // [mm^-2]
  double A = 31.7313;      // [-]
  double c0 = 2.3264;      // [N·s/mm]
  double f0 = -29.4830;    // [N]
  double n = 2.0;          // [-]
  std::vector<double> alpha_poly{44.00, 8.10, 5.10, -0.23};  // α(I) [N]
  std::vector<double> k0_poly{1.90, -1.40, 0.16, 0.01};      // k0(I) [N/mm]

  HysteresisShape shape() const { return {gamma, beta, A, n}; }
  BoucWenParams at(double current_a) const;
};

// Evaluates c[0] + c[1]·x + … (Horner).
double polynomial_value(const std::vector<double>& ascending_coefficients, double x);

struct SynthNoise {
  double loadcell_sigma_n = 3.0;   // white noise on the force [N] (3 mV at 1000 N/V)
  double hum_frequency_hz = 50.0;  // mains hum on the load cell
  double hum_amplitude_n = 2.0;    // [N], random phase per run
  double lvdt_sigma_mm = 0.005;    // white noise on the displacement [mm]
  int adc_bits = 16;               // quantisation of the recorded volts …
  double adc_range_v = 10.0;       // … over ±adc_range_v (step 2·range / 2^bits)

  double adc_step_v() const;
  // Standard deviation of (recorded force − truth force) [N] for a given
  // calibration: white noise, hum (amplitude/√2) and quantisation (step/√12).
  double force_noise_sigma_n(double newton_per_volt) const;
  double displacement_noise_sigma_mm(double mm_per_volt) const;
};

// What real rigs do around the steady stroke (all zero: the plain sine from
// t = 0). The motion, in cycles τ of the stroke: at rest for lead_in_s, the
// amplitude ramped linearly from 0 over ramp_up_cycles, held for
// hold_cycles, stopped at the centre for pause_s, held again for
// hold2_cycles, ramped down over ramp_down_cycles, then at rest to the end.
// x(t) = offset_mm + envelope(τ)·X·sin(2πτ).
struct RigProfile {
  double offset_mm = 0.0;       // LVDT offset of the rest position [mm]
  double lead_in_s = 0.0;
  double ramp_up_cycles = 0.0;
  double hold_cycles = 0.0;     // 0 with everything else 0: hold for the whole record
  double pause_s = 0.0;
  double hold2_cycles = 0.0;
  double ramp_down_cycles = 0.0;
  bool active() const {
    return offset_mm != 0.0 || lead_in_s != 0.0 || ramp_up_cycles != 0.0 || hold_cycles != 0.0 ||
           pause_s != 0.0 || hold2_cycles != 0.0 || ramp_down_cycles != 0.0;
  }
  // Start and end [s] of the first and second holds.
  double hold_start_s(double f) const { return lead_in_s + ramp_up_cycles / f; }
  double hold_end_s(double f) const { return hold_start_s(f) + hold_cycles / f; }
  double hold2_start_s(double f) const { return hold_end_s(f) + pause_s; }
  double hold2_end_s(double f) const { return hold2_start_s(f) + hold2_cycles / f; }
};

struct SynthOptions {
  Stroke stroke{4.0, 4.0};           // x(t) = X·sin(2πft), from x = 0 at t = 0
  RigProfile profile;                // lead-in, ramps, pauses, offset (default: none)
  double sample_rate_hz = 800.0;     // [Hz]
  double duration_s = 2.5;           // [s]; samples at k/fs for k = 0 … round(duration·fs) − 1
  std::vector<double> currents_a{0.0, 0.1, 0.2, 0.3, 0.4, 0.5,
                                 0.6, 0.7, 0.8, 0.9, 1.0, 1.1};  // one run each
  SynthTruth truth;
  double mm_per_volt = 1.0;          // LVDT calibration
  double newton_per_volt = 1000.0;   // load-cell calibration
  SynthNoise noise;
  std::uint64_t seed = 1;            // run i draws from mt19937_64 seeded with mix(seed, i)
};

struct SynthRun {
  double current_a = 0.0;
  BoucWenParams truth;             // the parameters at this current
  double hum_phase_rad = 0.0;      // the drawn mains-hum phase
  Eigen::VectorXd t_s;             // sample times [s]
  Eigen::VectorXd C1V, C2V;        // recorded LVDT and load-cell volts (noisy, quantised)
  Eigen::VectorXd displacement_mm; // noise-free x(t)
  Eigen::VectorXd velocity_mm_s;   // noise-free ẋ(t)
  Eigen::VectorXd z;               // hysteretic state from CVODE, z(0) = 0
  Eigen::VectorXd force_n;         // noise-free truth force
};

// All runs, in the order of options.currents_a. Throws mrid::Error for
// unusable options (non-positive rate/duration/calibration, no currents,
// β + γ ≤ 0, fewer than 2 samples).
std::vector<SynthRun> generate_synthetic_campaign(const SynthOptions& options);

// The recording of a run: from run.t_s, run.displacement_mm and the truth
// run.force_n, the noisy, quantised volts C1V and C2V and the hum phase, with
// run `run_index`'s own noise stream (as generate_synthetic_campaign).
void record_noisy_run(const SynthOptions& options, std::size_t run_index, SynthRun& run);

// Gauge-free size of the hysteretic force: α·z_saturation = α·(A/(β+γ))^(1/n) [N].
// Invariant under the (A, α, β, γ) scale symmetry, so fits can be compared on it.
double hysteretic_force_amplitude(const BoucWenParams& p);

}  // namespace mrid
