// Step 2: α(I) and k0(I) through the per-run values.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "fit/fit.h"

namespace mrid {

double Polynomial::operator()(double current_a) const {
  double y = 0.0;  // Horner, highest power first
  for (auto it = coefficients.rbegin(); it != coefficients.rend(); ++it) y = y * current_a + *it;
  return y;
}

std::string std_error_problem(const std::string& name, double relative) {
  char text[32];
  std::snprintf(text, sizeof text, "%.0f %%", 100.0 * relative);
  return name + ": standard error " + text + " of the value";
}

std::string correlation_problem(const std::string& a, const std::string& b, double correlation) {
  char r[32];
  std::snprintf(r, sizeof r, "%+.4f", correlation);
  return a + " and " + b + ": correlation " + r;
}

std::vector<double> distinct_currents(std::vector<double> currents) {
  std::sort(currents.begin(), currents.end());
  currents.erase(std::unique(currents.begin(), currents.end(),
                             [](double a, double b) { return std::abs(a - b) < 1e-9; }),
                 currents.end());
  return currents;
}

std::size_t distinct_current_count(std::vector<double> currents) {
  return distinct_currents(std::move(currents)).size();
}

PolynomialFit fit_polynomial(const std::vector<double>& currents, const std::vector<double>& values,
                             const std::vector<double>& std_errors, int degree) {
  const auto n = static_cast<Eigen::Index>(currents.size());
  if (n == 0 || values.size() != currents.size() || std_errors.size() != currents.size())
    throw Error("fit_polynomial: currents, values and standard errors differ in length");
  // With fewer distinct currents than coefficients the cubic is undetermined
  // (several strokes at one current add runs, not currents): lower the degree.
  const int deg = std::min<int>(degree, static_cast<int>(distinct_current_count(currents)) - 1);
  // Weights 1/σ²; a run without a usable σ gets the median weight.
  std::vector<double> w(n);
  std::vector<double> good;
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::isfinite(std_errors[i]) && std_errors[i] > 0) good.push_back(std_errors[i]);
  std::sort(good.begin(), good.end());
  const double fallback = good.empty() ? 1.0 : good[good.size() / 2];
  for (Eigen::Index i = 0; i < n; ++i) {
    const double s = (std::isfinite(std_errors[i]) && std_errors[i] > 0) ? std_errors[i] : fallback;
    w[i] = 1.0 / s;
  }
  Eigen::MatrixXd V(n, deg + 1);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int j = 0; j <= deg; ++j) V(i, j) = w[i] * std::pow(currents[i], j);
    y[i] = w[i] * values[i];
  }
  const Eigen::VectorXd c = V.colPivHouseholderQr().solve(y);
  PolynomialFit fit;
  fit.poly.coefficients.assign(degree + 1, 0.0);
  for (int j = 0; j <= deg; ++j) fit.poly.coefficients[j] = c[j];
  for (Eigen::Index i = 0; i < n; ++i) fit.residuals.push_back(values[i] - fit.poly(currents[i]));
  return fit;
}

HysteresisShape CurrentModel::shape_at(double current_a) const {
  if (!shape_varies()) return shape;
  const double A = std::exp(log_A(current_a));
  const double r = (shape.gamma - shape.beta) / shape.A;
  return saturation_shape(A, r, shape.n);
}

double CurrentModel::c0_at(double current_a) const {
  return c0_poly.coefficients.empty() ? c0 : c0_poly(current_a);
}

BoucWenParams CurrentModel::at(double current_a) const {
  const HysteresisShape s = shape_at(current_a);
  return {s.gamma, s.beta, s.A, c0_at(current_a), k0(current_a), alpha(current_a), f0, s.n};
}

}  // namespace mrid
