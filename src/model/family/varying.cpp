#include "model/family/varying.h"

#include <algorithm>
#include <stdexcept>

namespace mrid {

LaggedCurrent lag_current(const double* i, Eigen::Index n, double dt_s, double eta) {
  LaggedCurrent c{Eigen::VectorXd(n), Eigen::VectorXd::Zero(n)};
  if (n == 0) return c;
  if (!std::isfinite(eta)) {
    c.u = Eigen::Map<const Eigen::VectorXd>(i, n);
    return c;
  }
  // Exact for i linear across the interval: with a = e^{−ηh},
  // u₁ = a·u₀ + (1 − a)·i₀ + (i₁ − i₀)·(1 − (1 − a)/(ηh)).
  using J = ceres::Jet<double, 1>;
  const J e(eta, 0), eh = e * dt_s, a = exp(-eh);
  const J b = J(1.0) - a, ramp = J(1.0) - b / eh;
  J u(i[0]);
  c.u[0] = i[0];
  for (Eigen::Index k = 1; k < n; ++k) {
    u = a * u + b * i[k - 1] + ramp * (i[k] - i[k - 1]);
    c.u[k] = u.a;
    c.du_deta[k] = u.v[0];
  }
  return c;
}

VaryingTheta::VaryingTheta(const FamilyModel& model) : model_(model) {
  for (const auto& c : model.coefficients) {
    offset_.push_back(columns_);
    columns_ += static_cast<int>(c.size());
  }
  offset_.push_back(columns_);  // one past the last parameter's
  columns_ += 1;                // η
}

void VaryingTheta::values(double u, double* theta) const {
  const Point p = at(u, 0.0);
  std::copy_n(p.theta, parameters(), theta);
}

VaryingTheta::Point VaryingTheta::at(double u, double du_deta) const {
  if (parameters() > kMaxParameters) throw std::logic_error("VaryingTheta: too many parameters");
  Point p;
  p.u = u;
  for (int j = 0; j < parameters(); ++j) {
    const auto& c = model_.coefficients[static_cast<std::size_t>(j)];
    double y = 0.0, dy = 0.0;
    for (auto it = c.rbegin(); it != c.rend(); ++it) {
      dy = dy * u + y;
      y = y * u + *it;
    }
    const bool log_link = model_.log_link[static_cast<std::size_t>(j)];
    p.theta[j] = log_link ? std::exp(y) : y;
    p.scale[j] = log_link ? p.theta[j] : 1.0;
    p.eta_factor[j] = p.scale[j] * dy * du_deta;
  }
  return p;
}

void VaryingTheta::chain(const Point& point, const double* row, double* out) const {
  double eta = 0.0;
  for (int j = 0; j < parameters(); ++j) {
    double power = row[j] * point.scale[j];
    const int first = offset_[static_cast<std::size_t>(j)];
    const int count = offset_[static_cast<std::size_t>(j) + 1] - first;
    for (int m = 0; m < count; ++m, power *= point.u) out[first + m] = power;
    eta += row[j] * point.eta_factor[j];
  }
  out[columns_ - 1] = eta;
}

}  // namespace mrid
