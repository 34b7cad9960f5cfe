// Conditioning of one run: low-pass, differentiation to velocity and
// acceleration, and the choice of the steady-state span to fit.
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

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
// naming `file` when the signal has no excitation, less than one cycle, or
// is not periodic (the crossing intervals scatter by over 20 %: white noise;
// condition_run fits such records as records without a stroke).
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
  bool steady_window = true;  // automatic span = the steady cycles (signal/steady.h); false =
                              // skip span.skip_cycles from the record start (the user set it)
  bool centre = true;         // remove the displacement offset (mean over the span); the
                              // thesis mode never centres
  SpanOptions span;
};

// How the fitted span was chosen.
enum class SpanSource {
  kSteady,    // the steady cycles found in the displacement envelope
  kExplicit,  // [span] first/last_sample, --first-sample/--last-sample
  kThesis,    // the seed's 100:350
  kSkip,      // whole cycles after span.skip_cycles (the user's choice, or no steady part)
  kRecord,    // a record without a stroke: all of it but the filter-edge margins
};
const char* to_string(SpanSource s);

struct ConditionedRun {
  double current_a = 0.0;
  std::string file;
  std::optional<int> segment;        // acquisition within the file (io/trace.h)
  double sample_rate_hz = 0.0;
  double cutoff_hz = 0.0;            // the one used
  bool zero_phase = true;
  Eigen::VectorXd x_mm;              // filtered displacement, whole record
  Eigen::VectorXd v_mm_s;            // velocity from x_mm
  Eigen::VectorXd a_mm_s2;           // acceleration from v_mm_s
  Eigen::VectorXd force_n;           // filtered force
  Eigen::VectorXd force_raw_n;       // calibrated, unfiltered force
  Eigen::VectorXd current_series_a;  // per-sample coil current when it varies (io/trace.h); else empty
  bool has_stroke = true;            // false: the displacement is not a periodic stroke (white
                                     // noise); the span is a window, stroke_frequency_hz is 0
  double stroke_frequency_hz = 0.0;  // estimated from the data
  double stroke_amplitude_mm = 0.0;  // half peak-to-peak over the span (no stroke: √2 × RMS)
  double x_offset_mm = 0.0;          // removed from x_mm: the LVDT's mean over the span, so that
                                     // k0·x and f0 are separable
  Span span;                         // the samples the fitter uses
  SpanSource span_source = SpanSource::kSteady;
  // The fitted force over the span is --robust's pseudo-observations
  // (fit/robust.h), not the measurement: no outliers are judged on it.
  bool pseudo_observations = false;
  std::vector<std::string> warnings; // "file: …" (no steady part, few steady cycles)
};

// "FILE" or "FILE (segment K)": how messages name a run (the acquisition too
// when the file holds several).
std::string run_name(const std::string& file, const std::optional<int>& segment);
inline std::string run_name(const ConditionedRun& run) { return run_name(run.file, run.segment); }

// Validates and conditions one run. Throws mrid::Error naming the run's file for
// NaN/Inf samples, no excitation, fewer samples than one cycle.
ConditionedRun condition_run(const RunTrace& run, const ConditionOptions& options);

}  // namespace mrid
