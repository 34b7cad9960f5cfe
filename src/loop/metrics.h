// What a run is judged by (ISO 2631-1 and the seed's Table 6.1), over the
// samples from the settling time on.
#pragma once
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "loop/simulate.h"

namespace mrid {

struct LoopMetrics {
  double aw_rms_m_s2 = 0.0;   // W_k-weighted RMS acceleration
  double vdv_m_s175 = 0.0;    // vibration dose value (∫a_w⁴ dt)^¼ [m/s^1.75]
  double crest_factor = 0.0;  // peak |a_w| / a_w RMS
  double mtvv_m_s2 = 0.0;     // largest 1 s running RMS of a_w (linear window)
  double accel_rms_m_s2 = 0.0;   // unweighted
  double accel_peak_m_s2 = 0.0;
  // Harmonic excitations: the first harmonic of ẍ at the excitation
  // frequency [g] (the seed's "acceleration at 4 Hz") and the seat's
  // displacement amplitude (max − min)/2 [mm]; NaN otherwise.
  double accel_at_frequency_g = 0.0, mass_amplitude_mm = 0.0;
  double stroke_peak_mm = 0.0, stroke_rms_mm = 0.0;  // relative displacement x − y − (its value at rest)
  double force_min_n = 0.0, force_max_n = 0.0, force_peak_n = 0.0;
  double current_rms_a = 0.0;
  // Force tracking: delivered at t_{k+1} minus demanded at t_k (the demand
  // in force over that hold).
  double tracking_rms_n = 0.0, tracking_worst_n = 0.0;
};

// The metrics' names in loop.json and their values, in one order.
std::vector<std::pair<std::string, double>> metric_values(const LoopMetrics& m);

// From the first sample at or after settle_s. frequency_hz > 0 for a
// harmonic (its whole cycles in the window are used for the first harmonic).
LoopMetrics loop_metrics(const LoopSeries& s, double settle_s, double frequency_hz);

// The amplitude of `signal`'s component at f_hz over the window's whole
// cycles (a one-bin DFT; exact for a sine on whole cycles).
double harmonic_amplitude(const std::vector<double>& t_s, const std::vector<double>& signal, std::size_t first,
                          double f_hz);

}  // namespace mrid
