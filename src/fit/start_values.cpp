#include "fit/start_values.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace mrid::fit_internal {

StartPoint linear_head_fit(const FitData& d, const HysteresisShape& shape, int substeps) {
  const Eigen::VectorXd zp = simulate_z(shape, d.x_path, 0.0, substeps);
  const Eigen::Index n = d.x().size();
  Eigen::MatrixXd X(n, 4);
  X.col(0) = d.v();
  X.col(1) = d.x();
  X.col(2) = zp.segment(d.prelude, n);
  X.col(3).setOnes();
  const Eigen::Vector4d c = X.colPivHouseholderQr().solve(d.f());
  StartPoint p;
  p.shape = shape;
  p.c0 = c[0];
  p.k0 = c[1];
  p.alpha = c[2];
  p.f0 = c[3];
  p.ssr = (X * c - d.f()).squaredNorm();
  if (!std::isfinite(p.ssr)) p.ssr = HUGE_VAL;
  return p;
}

namespace {

// The first cycle of the span, with the same prelude, keeps the grid cheap.
FitData first_cycle(const FitData& d, double samples_per_cycle) {
  const Eigen::Index len =
      std::min<Eigen::Index>(d.x().size(), static_cast<Eigen::Index>(std::ceil(samples_per_cycle)));
  FitData w = d;
  w.count = len;
  w.x_path = d.x_path.head(d.prelude + len);
  return w;
}

}  // namespace

std::vector<StartPoint> grid_start_points(const FitData& d, double amplitude,
                                          double samples_per_cycle, int count) {
  const FitData w = first_cycle(d, samples_per_cycle);
  // A·X from 0.25 (z never saturates: nearly viscous) to 64 (z switches
  // within 2 % of the stroke: nearly Coulomb). Nine A values, a factor of 2
  // apart, and six unloading/loading ratios r = (γ − β)/A, up to the strongly
  // asymmetric shapes of real dampers (r ≈ 5–50 on the UTFSM recordings): the
  // LM polish needs a start in the right basin, not a precise one.
  const int na = 9;
  const double lo = std::log(0.25 / amplitude), hi = std::log(64.0 / amplitude);
  const double ratios[] = {-0.5, 0.5, 1.5, 2.5, 6.0, 15.0};
  std::vector<StartPoint> best_per_a;
  for (int i = 0; i < na; ++i) {
    const double A = std::exp(lo + (hi - lo) * i / (na - 1));
    StartPoint best;
    best.ssr = HUGE_VAL;
    for (double r : ratios) {
      const HysteresisShape s = saturation_shape(A, r);
      const StartPoint p = linear_head_fit(w, s, rk4_substeps(s, w.dx_max));
      if (p.ssr < best.ssr) best = p;
    }
    best_per_a.push_back(best);
  }
  std::sort(best_per_a.begin(), best_per_a.end(),
            [](const StartPoint& a, const StartPoint& b) { return a.ssr < b.ssr; });
  best_per_a.resize(std::min<std::size_t>(best_per_a.size(), std::max(1, count)));
  return best_per_a;
}

}  // namespace mrid::fit_internal
