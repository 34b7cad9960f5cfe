// Level diagnosis: the least-squares gain and offset that take a prediction to
// a measurement (measured ≈ gain·predicted + offset), with their standard
// errors and the error that remains after them (the "shape error").
//
// Records of one damper taken in another session are often stronger or
// weaker as a whole (the fluid's temperature, particles settled in it, the
// current driver's calibration, the load cell's gain and zero): a gain and an
// offset separate that level drift from the model's error in shape.
#pragma once
#include <Eigen/Core>
#include <limits>

namespace mrid {

struct LevelFit {
  static constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();
  double gain = kUndefined;       // g in measured ≈ g·predicted + b
  double offset_n = kUndefined;   // b [N]
  // Newey–West (HAC) standard errors: the residuals left by a model repeat
  // every cycle, and iid errors would understate these by the square root of
  // the correlation length.
  double gain_se = kUndefined, offset_se_n = kUndefined;
  // RMS(measured − g·predicted − b) / peak |measured − b|: the measured force
  // brought to the model's level, (measured − b)/g, scored against the
  // prediction as nrmse scores the record. It is unchanged when the
  // measurement is scaled and shifted (a·measured + c gives a·g, a·b + c and
  // the same score), so a drifted record scores as the undrifted one would.
  double nrmse_shape = kUndefined;
  long samples = 0;

  bool defined() const;  // gain and offset finite (the prediction was not constant)
};

// Over measured/predicted (same length). `correlation_samples`: the samples
// over which residuals repeat (one stroke cycle; 0: none known), the least
// bandwidth of the HAC covariance. A constant prediction leaves gain and
// offset undefined (NaN); fewer than 3 samples leave the errors undefined.
LevelFit fit_level(const Eigen::VectorXd& measured, const Eigen::VectorXd& predicted,
                   int correlation_samples = 0);

// A gain far enough from 1 to call the record stronger or weaker than the
// model: |g − 1| beyond kLevelGainTolerance plus two standard errors (its
// ≈ 95 % interval lies wholly outside 1 ± 5 %). 5 %: a gain error that small
// costs at most ≈ 3.5 % of peak in nrmse (5 % of a force whose RMS is ≈ 0.7 of
// its peak), less than the models' usual error in shape on real records.
inline constexpr double kLevelGainTolerance = 0.05;
bool level_drifted(const LevelFit& level);

}  // namespace mrid
