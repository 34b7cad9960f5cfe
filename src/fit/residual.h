// Internal to the fit stage: the data one run contributes to a least-squares
// problem and the Ceres cost functions over it.
#pragma once
#include <ceres/ceres.h>

#include <Eigen/Core>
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

struct FitData {
  double current_a = 0.0;
  std::string file;
  Eigen::VectorXd x_path;    // prelude then span displacement [mm]
  Eigen::Index prelude = 0;  // samples before the span in x_path
  Eigen::VectorXd x, v, f;   // span: displacement [mm], velocity [mm/s], force [N]
  double dx_max = 0.0;       // largest |Δx| between samples of x_path
};

// Residuals against `force` (the raw force by default, the filtered one in
// thesis mode); the prelude brings z to its periodic steady state.
FitData make_fit_data(const ConditionedRun& run, bool thesis, int prelude_cycles);

// z over the span and ∂z/∂(shape block), shape block of `coding`.
void z_and_sensitivities(const FitData& d, const ShapeCoding& coding, const double* shape,
                         int substeps, Eigen::VectorXd& z, Eigen::MatrixXd& dz);

// Per-run model: blocks (shape, [c0, k0, α, f0]); residual = model − measured.
class RunCost final : public ceres::CostFunction {
 public:
  RunCost(const FitData& data, ShapeCoding coding, int substeps);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const FitData& data_;
  ShapeCoding coding_;
  int substeps_;
};

// Joint model: blocks (shape, [c0, f0], α-poly[4], k0-poly[4]).
class JointRunCost final : public ceres::CostFunction {
 public:
  JointRunCost(const FitData& data, ShapeCoding coding, int substeps, int degree);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const FitData& data_;
  ShapeCoding coding_;
  int substeps_;
  int degree_;
};

// Heteroscedasticity- and autocorrelation-consistent covariance (Newey–West,
// Bartlett kernel): bread = (JᵀJ)⁻¹, meat = Σ_l w_l Σ_k g_k g_{k−l}ᵀ, g_k = r_k J_kᵀ.
// The plain σ²(JᵀJ)⁻¹ understates errors when residuals are correlated (hum,
// filtered noise), and the issue asks for errors that are honest.
Eigen::MatrixXd hac_covariance(const Eigen::MatrixXd& bread, const Eigen::MatrixXd& J,
                               const Eigen::VectorXd& r);

}  // namespace mrid::fit_internal
