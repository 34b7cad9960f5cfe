// Internal to the fit stage: the data one run contributes to a least-squares
// problem and the Ceres cost functions over it.
#pragma once
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <mutex>
#include <string>
#include <vector>

#include "fit/fit.h"

namespace mrid::fit_internal {

enum class ShapeGauge {
  kSaturation,  // block [A, r(, n)]: γ = A(1+r)/2, β = A(1−r)/2
  kNone,        // block [γ, β, A(, n)]: the seed's seven free parameters
};

struct ShapeCoding {
  ShapeGauge gauge = ShapeGauge::kSaturation;
  bool free_n = false;
  int size() const { return (gauge == ShapeGauge::kSaturation ? 2 : 3) + (free_n ? 1 : 0); }
};

HysteresisShape decode_shape(const ShapeCoding& coding, const double* block);
std::vector<double> encode_shape(const ShapeCoding& coding, const HysteresisShape& shape);

// Rescales (γ, β, A, α) so that z saturates at 1 (see fit.h, "Gauge").
BoucWenParams to_saturation_gauge(const BoucWenParams& p);

// Views of the conditioned run's span (no copies: at 200 000 samples a copy
// of x, v and f is 5 MB); the run must outlive its FitData.
struct FitData {
  double current_a = 0.0;
  std::string file;
  Eigen::VectorXd x_path;    // prelude then span displacement [mm]
  Eigen::Index prelude = 0;  // samples before the span in x_path
  double dx_max = 0.0;       // largest |Δx| between samples of x_path
  const Eigen::VectorXd* x_src = nullptr;  // whole-record displacement [mm]
  const Eigen::VectorXd* v_src = nullptr;  // velocity [mm/s]
  const Eigen::VectorXd* f_src = nullptr;  // the force fitted [N]
  Eigen::Index first = 0, count = 0;       // the span in those records

  auto x() const { return x_src->segment(first, count); }
  auto v() const { return v_src->segment(first, count); }
  auto f() const { return f_src->segment(first, count); }
};

// Residuals against `force` (the raw force by default, the filtered one in
// thesis mode); the prelude brings z to its periodic steady state.
FitData make_fit_data(const ConditionedRun& run, bool thesis, int prelude_cycles);

// z over the span and ∂z/∂(shape block), shape block of `coding`.
void z_and_sensitivities(const FitData& d, const ShapeCoding& coding, const double* shape,
                         int substeps, Eigen::VectorXd& z, Eigen::MatrixXd& dz);

// The per-run model's residuals (model − measured) and Jacobian, columns
// [shape block | c0, k0, α, f0], at the given parameters.
Eigen::MatrixXd run_jacobian(const FitData& d, const ShapeCoding& coding, const double* shape,
                             const double* lin, int substeps, Eigen::VectorXd& residuals);

// z and ∂z/∂(shape block) over a run's span for the shape last asked for.
// Residuals are handed to Ceres in chunks (so its per-thread Jacobian scratch
// is chunk-sized, not n × p), but z at any sample depends on the whole path
// before it: the chunks of one run share this cache, integrated once per
// parameter vector. Chunk evaluations hold the lock while they read it.
class Trajectory {
 public:
  Trajectory(const FitData& data, ShapeCoding coding, int substeps)
      : data_(data), coding_(coding), substeps_(substeps) {}
  const FitData& data() const { return data_; }
  const ShapeCoding& coding() const { return coding_; }

  struct View {
    std::unique_lock<std::mutex> lock;
    const Eigen::VectorXd& z;
    const Eigen::MatrixXd& dz;  // valid when asked with_jacobian
  };
  View at(const double* shape, bool with_jacobian) const;

 private:
  const FitData& data_;
  ShapeCoding coding_;
  int substeps_;
  mutable std::mutex mutex_;
  mutable std::vector<double> key_;
  mutable bool has_jacobian_ = false;
  mutable Eigen::VectorXd z_;
  mutable Eigen::MatrixXd dz_;
};

// Samples per residual block.
inline constexpr Eigen::Index kChunkSamples = 1024;

// Per-run model, samples [begin, begin + count) of the span: blocks
// (shape, [c0, k0, α, f0]); residual = model − measured.
class RunCost final : public ceres::CostFunction {
 public:
  RunCost(const Trajectory& trajectory, Eigen::Index begin, Eigen::Index count);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Trajectory& trajectory_;
  Eigen::Index begin_, count_;
};

// Joint model, same chunking. The shape's A and the viscous c0 vary with
// current like α and k0 (on real dampers they do: the UTFSM damper's per-run
// A falls from 15 to 3.8 and c0 rises from 1.1 to 4.0 N·s/mm between 0 and
// 1 A), the asymmetry r and f0 are shared. Blocks: ([r(, n)], ln A-poly,
// c0-poly, [f0], α-poly, k0-poly), polynomials of `degree` in the current;
// A = exp(ln A-poly) keeps z bounded at every current.
class JointRunCost final : public ceres::CostFunction {
 public:
  JointRunCost(const Trajectory& trajectory, Eigen::Index begin, Eigen::Index count, int degree);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Trajectory& trajectory_;
  Eigen::Index begin_, count_;
  int degree_;
};

// (JᵀJ)⁻¹ by a column-equilibrated eigen-decomposition, directions below
// 1e-12 of the largest dropped (a pseudo-inverse: gauge null directions).
Eigen::MatrixXd normal_pseudo_inverse(const Eigen::MatrixXd& J);

// Heteroscedasticity- and autocorrelation-consistent covariance (Newey–West,
// Bartlett kernel): bread = (JᵀJ)⁻¹, meat = Σ_l w_l Σ_k g_k g_{k−l}ᵀ, g_k = r_k J_kᵀ.
// The plain σ²(JᵀJ)⁻¹ understates errors when residuals are correlated (hum,
// filtered noise), and the issue asks for errors that are honest.
// Takes J by value and turns it into the scores in place (one n × p buffer);
// the lag sum costs one n × p product (moving window sums), not one per lag.
// `min_lags`: a correlation length the caller knows of (a stroke cycle, over
// which a model's error repeats) that the automatic bandwidth must cover.
Eigen::MatrixXd hac_covariance(const Eigen::MatrixXd& bread, Eigen::MatrixXd J,
                               const Eigen::VectorXd& r, int min_lags = 0);

}  // namespace mrid::fit_internal
