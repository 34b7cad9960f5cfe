// Conditioning of one run: low-pass, differentiation to velocity and
// acceleration, and the choice of the steady-state span to fit.
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>

#include "io/trace.h"

namespace mrid {

// 2nd-order accurate derivative: central differences inside, 2nd-order
// one-sided differences at both ends. Same length as y.
Eigen::VectorXd differentiate(const Eigen::VectorXd& y, double dt);

struct SpanOptions {
  std::optional<Eigen::Index> first_sample;  // explicit range overrides the automatic choice
  std::optional<Eigen::Index> last_sample;   // inclusive
  int cycles = 0;                            // whole cycles to keep; 0 = as many as fit
  double skip_cycles = 1.0;                  // start-up transient dropped before the span
};

struct Span {
  Eigen::Index first = 0;  // 0-based first sample
  Eigen::Index count = 0;  // number of samples
  int cycles = 0;          // whole stroke cycles contained (0 for an explicit range)
};

// Stroke period of a roughly sinusoidal displacement [s], from the mean-removed
// signal's upward zero crossings (sub-sample interpolated). Throws mrid::Error
// naming `file` when the signal has no excitation or less than one cycle.
double estimate_stroke_period(const Eigen::VectorXd& x_mm, double sample_rate_hz,
                              const std::string& file);

// Whole cycles after the transient, or the explicit range. Throws mrid::Error
// naming `file` when the range is outside the record or too short.
Span select_span(const Eigen::VectorXd& x_mm, double sample_rate_hz, double period_s,
                 const SpanOptions& options, const std::string& file);

struct ConditionOptions {
  double cutoff_hz = 0.0;   // 0 = automatic: 9 × stroke frequency (36 Hz on the 4 Hz bench,
                            // the seed's butter(2, 0.09) at 800 Hz), capped at 0.4 × fs
  bool zero_phase = true;   // false = the seed's causal filter (thesis-compatible)
  bool thesis = false;      // the seed's whole procedure: causal filter, backward-difference
                            // velocity, span 100:350 at 800 Hz (scaled for other rates)
  SpanOptions span;
};

struct ConditionedRun {
  double current_a = 0.0;
  std::string file;
  double sample_rate_hz = 0.0;
  double cutoff_hz = 0.0;            // the one used
  bool zero_phase = true;
  Eigen::VectorXd x_mm;              // filtered displacement, whole record
  Eigen::VectorXd v_mm_s;            // velocity from x_mm
  Eigen::VectorXd a_mm_s2;           // acceleration from v_mm_s
  Eigen::VectorXd force_n;           // filtered force
  Eigen::VectorXd force_raw_n;       // calibrated, unfiltered force
  double stroke_frequency_hz = 0.0;  // estimated from the data
  double stroke_amplitude_mm = 0.0;  // half peak-to-peak over the span
  Span span;                         // the samples the fitter uses
};

// Validates and conditions one run. Throws mrid::Error naming the run's file for
// NaN/Inf samples, no excitation, fewer samples than one cycle.
ConditionedRun condition_run(const RunTrace& run, const ConditionOptions& options);

}  // namespace mrid
