#include "fit/level.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "fit/residual.h"

namespace mrid {

bool LevelFit::defined() const { return std::isfinite(gain) && std::isfinite(offset_n); }

LevelFit fit_level(const Eigen::VectorXd& measured, const Eigen::VectorXd& predicted,
                   int correlation_samples) {
  if (measured.size() != predicted.size() || measured.size() == 0)
    throw Error("fit_level: needs measured and predicted forces of the same, non-zero length (got " +
                std::to_string(measured.size()) + " and " + std::to_string(predicted.size()) + ")");
  LevelFit f;
  const Eigen::Index n = measured.size();
  f.samples = static_cast<long>(n);
  // Centred, the two regressors are orthogonal: the normal matrix is diagonal
  // and the gain does not mix with the mean force's rounding.
  const double p_mean = predicted.mean(), m_mean = measured.mean();
  const Eigen::VectorXd pc = predicted.array() - p_mean;
  const Eigen::VectorXd mc = measured.array() - m_mean;
  const double spp = pc.squaredNorm();
  // A prediction constant to rounding has no level to compare.
  const double p_scale = predicted.cwiseAbs().maxCoeff();
  if (!(spp > static_cast<double>(n) * std::pow(1e-12 * std::max(p_scale, 1e-300), 2))) return f;
  f.gain = pc.dot(mc) / spp;
  f.offset_n = m_mean - f.gain * p_mean;
  const Eigen::VectorXd r = mc - f.gain * pc;
  f.nrmse_shape = std::sqrt(r.squaredNorm() / static_cast<double>(n)) /
                  (measured.array() - f.offset_n).abs().maxCoeff();
  if (n < 3) return f;
  Eigen::MatrixXd J(n, 2);
  J.col(0) = pc;
  J.col(1).setOnes();
  Eigen::MatrixXd bread = Eigen::MatrixXd::Zero(2, 2);
  bread(0, 0) = 1.0 / spp;
  bread(1, 1) = 1.0 / static_cast<double>(n);
  // Newey–West rather than σ²(JᵀJ)⁻¹: a model's error repeats every stroke
  // cycle, so neighbouring residuals are far from independent; the bandwidth
  // covers one cycle.
  const int lags = static_cast<int>(std::min<Eigen::Index>(std::max(0, correlation_samples), n));
  const Eigen::Matrix2d C = fit_internal::hac_covariance(bread, std::move(J), r, lags);
  // (gain, mean level a) → (gain, b = a − gain·p̄).
  f.gain_se = std::sqrt(C(0, 0));
  f.offset_se_n = std::sqrt(std::max(0.0, C(1, 1) + p_mean * p_mean * C(0, 0) - 2 * p_mean * C(0, 1)));
  return f;
}

bool level_drifted(const LevelFit& level) {
  if (!level.defined()) return false;
  const double se = std::isfinite(level.gain_se) ? level.gain_se : 0.0;
  return std::abs(level.gain - 1.0) > kLevelGainTolerance + 2.0 * se;
}

}  // namespace mrid
