// Time-varying coil current (white-noise tests with a current channel): the
// current reaching the coil lags the driver's command by a first-order lag
// u̇ = −η(u − i) (Spencer et al. 1997), and every current-dependent parameter
// follows u(t). The joint model's coefficients and η are then the fitted
// quantities, and θ at each sample carries its derivative in them.
#pragma once
#include <ceres/jet.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "model/family/family.h"

namespace mrid {

// u at every sample of the driver's current i (linear between samples, u
// starting at i[0]: the coil settled before the record) and ∂u/∂η. η = ∞
// means no lag (u = i).
struct LaggedCurrent {
  Eigen::VectorXd u, du_deta;
};
LaggedCurrent lag_current(const double* i, Eigen::Index n, double dt_s, double eta_per_s);

// θ(u) of a FamilyModel with its derivatives in the model's coefficients
// (flat() order) and then η: column count coefficient_count() + 1.
class VaryingTheta {
 public:
  explicit VaryingTheta(const FamilyModel& model);
  int parameters() const { return static_cast<int>(model_.coefficients.size()); }
  int columns() const { return columns_; }

  void values(double u, double* theta) const;

  // θ and what ∂θ/∂q needs at one coil current, evaluated once and used for
  // every chain() there (the stages of an interval).
  static constexpr int kMaxParameters = 16;
  struct Point {
    double u = 0.0;
    double theta[kMaxParameters];
    double scale[kMaxParameters];       // ∂θ_j/∂(its polynomial): θ_j (log link) or 1
    double eta_factor[kMaxParameters];  // ∂θ_j/∂η
  };
  Point at(double u, double du_deta) const;

  // out = row · ∂θ/∂q (row: one value per parameter; out: columns() values),
  // the chain rule for sensitivities carried explicitly.
  void chain(const Point& point, const double* row, double* out) const;

  // θ as Jets whose N derivative lanes are columns q0 … q0+N−1 (lanes past
  // the last column are zero); `du_deta` is ∂u/∂η at this u.
  template <int N>
  void jets(double u, double du_deta, int q0, ceres::Jet<double, N>* theta) const {
    const Point p = at(u, du_deta);
    for (int j = 0; j < parameters(); ++j) {
      theta[j] = ceres::Jet<double, N>(p.theta[j]);
      const int first = offset_[static_cast<std::size_t>(j)], count = offset_[static_cast<std::size_t>(j) + 1] - first;
      double power = p.scale[j];
      for (int m = 0; m < count; ++m, power *= u) {
        const int lane = first + m - q0;
        if (lane >= 0 && lane < N) theta[j].v[lane] = power;
      }
      const int eta_lane = columns_ - 1 - q0;
      if (eta_lane >= 0 && eta_lane < N) theta[j].v[eta_lane] = p.eta_factor[j];
    }
  }


 private:
  const FamilyModel& model_;
  std::vector<int> offset_;  // first flat column of each parameter's coefficients
  int columns_ = 0;
};

// The midpoint of the current over the interval into sample k (what the
// steps use: the parameters change within the interval) and its η derivative.
inline double interval_mean(const Eigen::VectorXd& a, Eigen::Index k) { return 0.5 * (a[k - 1] + a[k]); }

}  // namespace mrid
