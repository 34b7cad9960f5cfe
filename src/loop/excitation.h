// The base (cockpit floor) motions the seat is driven with, sampled on the
// loop's integration grid: displacement y [mm], velocity ẏ [mm/s] and
// acceleration ÿ [mm/s²] at t_k = k·dt.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace mrid {

inline constexpr double kStandardGravity = 9806.65;  // mm/s²

struct BaseMotion {
  double dt_s = 0.0;
  std::vector<double> y_mm, v_mm_s, a_mm_s2;
  std::size_t size() const { return y_mm.size(); }
};

enum class ExcitationKind {
  harmonic,  // y = Y·sin(2πft)
  step,      // y rises by `amplitude_mm` at `at_s` (a raised-cosine over rise_s)
  random,    // Gaussian base acceleration with the PSD given by points (seeded)
  record,    // a measured floor acceleration or displacement from a CSV
  sweep,     // harmonic runs at frequencies f0 … f1 (log-spaced), for transmissibility
};

struct ExcitationSpec {
  std::string name;  // as loop.json names it ("harmonic 4 Hz", or the manifest's)
  ExcitationKind kind = ExcitationKind::harmonic;
  // harmonic and sweep: frequency and amplitude (either the displacement's,
  // or the acceleration's in g: the seed's 0.12 g).
  double frequency_hz = 4.0;
  double amplitude_mm = 0.0;  // 0: from accel_g
  double accel_g = 0.12;
  // step
  double step_mm = 50.0, step_at_s = 1.0, rise_s = 0.01;
  // random: one-sided acceleration PSD [(m/s²)²/Hz] at frequencies [Hz],
  // log-log interpolated between them and zero outside; `seed` fixes the
  // phases and amplitudes.
  std::vector<double> psd_frequency_hz, psd_m2_s4_hz;
  unsigned long long seed = 1;
  // record: CSV with a time column and an acceleration (m/s²) or displacement (mm) column.
  std::filesystem::path file;
  std::string time_column = "t_s", value_column = "a_m_s2";
  bool value_is_displacement = false;
  // sweep
  double sweep_f0_hz = 1.0, sweep_f1_hz = 10.0;
  int sweep_points = 10;
  // Simulated time and the start-up span the metrics leave out (for a
  // sweep: per frequency). ≤ 0: the kind's default (see default_timing).
  double duration_s = 0.0, settle_s = -1.0;
};

// The kind's durations where the spec leaves them unset: harmonic 8 s with
// 3 s settling (the lightly damped seat's transient at the lowest current
// decays in under 3 s), step 4 s from 0.5 s, random and record their
// length with 2 s settling, a sweep 6 s per frequency with 3 s settling.
ExcitationSpec with_default_timing(ExcitationSpec spec);

// The harmonic's displacement amplitude [mm] (from accel_g when amplitude_mm is 0).
double harmonic_amplitude_mm(const ExcitationSpec& spec, double frequency_hz);

// The base motion on the grid dt_s over spec.duration_s (after
// with_default_timing). A sweep's motion is one harmonic: `frequency_hz`.
// Throws mrid::Error naming the spec (and the file for a record).
BaseMotion base_motion(const ExcitationSpec& spec, double dt_s, double frequency_hz);
BaseMotion base_motion(const ExcitationSpec& spec, double dt_s);

// The sweep's frequencies: sweep_points log-spaced from f0 to f1.
std::vector<double> sweep_frequencies(const ExcitationSpec& spec);

// "harmonic:f=4,g=0.12", "harmonic:f=5,mm=1.2", "step:mm=50,at=1",
// "random:psd=1:0.01;20:0.01,seed=3,duration=60", "record:file=floor.csv,column=a_m_s2",
// "sweep:f0=1,f1=10,points=10,g=0.12"; keys also duration=, settle=.
ExcitationSpec parse_excitation(const std::string& text);

// The seed's: 0.12 g at 4 Hz and at 5 Hz, and the 50 mm step.
std::vector<ExcitationSpec> default_excitations();

}  // namespace mrid
