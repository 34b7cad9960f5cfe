// Samples of a fitted span whose residual lies far outside the scatter of
// the rest: a load-cell spike, a dropped LVDT sample. Least squares lets one
// such spike pull the whole fit (a single 10x spike can triple a run's RMSE),
// so they are counted and reported with their times rather than left to
// hide in the score.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace mrid {

// A residual is an outlier when it lies more than kOutlierSigmas robust
// standard deviations (1.4826 × the median absolute deviation) from what the
// other cycles leave at the same phase of the stroke: for Gaussian scatter a
// chance of 2e-9 a sample, so a 200 000-sample record has none by chance.
// The model's own error repeats every cycle (a real damper's loop is
// rounder at reversal than any of the families), so it is taken out first:
// judged on the raw residual, every reversal of the shared real recordings
// would count as a spike. Without a stroke, the phase is replaced by the
// neighbouring samples (a running median of 5).
inline constexpr double kOutlierSigmas = 6.0;
// Outliers that carry under 1 % of the squared residual move the run's RMSE
// by under 0.5 %: counted, not warned of (the 1 kHz real recordings hold a
// few such samples of their >50 Hz force content).
inline constexpr double kOutlierShareWarned = 0.01;

struct Outliers {
  std::size_t samples = 0;        // residuals beyond the threshold
  std::size_t bursts = 0;         // runs of neighbouring such samples
  double threshold_n = 0.0;       // kOutlierSigmas robust SDs [N]
  double share = 0.0;             // their part of the sum of squared residuals
  std::vector<double> times_s;    // start of the first few bursts, s from the record's first sample
};

// `residual_n`: model − measured (`measured_n`) over the span, whose first sample is
// `first_sample` of the record sampled at `sample_rate_hz`; `stroke_hz`:
// the stroke's frequency (0 without a periodic stroke).
Outliers find_outliers(const Eigen::VectorXd& residual_n, const Eigen::VectorXd& measured_n, long first_sample,
                       double sample_rate_hz, double stroke_hz);

// "FILE: 3 samples in 1 burst … at t = 12.35 s"; nothing when there are none.
std::optional<std::string> outlier_warning(const std::string& run, const Outliers& o);

}  // namespace mrid
