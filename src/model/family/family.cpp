#include "model/family/family.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "model/family/state_space.h"

namespace mrid {

int Family::index_of(const std::string& parameter) const {
  const auto& ps = parameters();
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (ps[i].name == parameter) return static_cast<int>(i);
  return -1;
}

std::string family_names() {
  std::string out;
  for (const Family* f : model_families()) out += (out.empty() ? "" : ", ") + f->name();
  return out;
}

const Family* find_family(const std::string& name) {
  for (const Family* f : model_families())
    if (f->name() == name) return f;
  return nullptr;
}

namespace {
double horner(const std::vector<double>& c, double x) {
  double y = 0.0;
  for (auto it = c.rbegin(); it != c.rend(); ++it) y = y * x + *it;
  return y;
}
}  // namespace

std::vector<double> FamilyModel::at(double current_a) const {
  std::vector<double> theta(coefficients.size());
  for (std::size_t j = 0; j < coefficients.size(); ++j) {
    const double p = horner(coefficients[j], current_a);
    theta[j] = log_link[j] ? std::exp(p) : p;
  }
  return theta;
}

std::vector<double> FamilyModel::flat() const {
  std::vector<double> out;
  for (const auto& c : coefficients) out.insert(out.end(), c.begin(), c.end());
  return out;
}

void FamilyModel::set_flat(const std::vector<double>& values) {
  std::size_t k = 0;
  for (auto& c : coefficients)
    for (double& v : c) v = values.at(k++);
}

int FamilyModel::coefficient_count() const {
  int n = 0;
  for (const auto& c : coefficients) n += static_cast<int>(c.size());
  return n;
}

Eigen::VectorXd simulate_force(const Family& family, const std::vector<double>& theta,
                               const SamplePath& path) {
  Eigen::VectorXd f(path.outputs());
  family.simulate(theta.data(), path, f.data(), nullptr);
  return f;
}

SamplePath head_of(const SamplePath& path, Eigen::Index samples) {
  SamplePath h = path;
  h.size = std::min(path.size, path.prelude + samples);
  return h;
}

std::vector<std::vector<double>> linear_grid_starts(const Family& family, const SamplePath& path,
                                                    const double* force,
                                                    const std::vector<int>& linear,
                                                    const std::vector<std::vector<double>>& grid,
                                                    int keep) {
  const Eigen::Index n = path.outputs();
  const int p = family.parameter_count();
  const Eigen::Map<const Eigen::VectorXd> f(force, n);
  Eigen::VectorXd model(n);
  Eigen::MatrixXd jac(n, p);
  std::vector<std::pair<double, std::vector<double>>> scored;
  for (std::vector<double> theta : grid) {
    for (int j : linear) theta[static_cast<std::size_t>(j)] = 0.0;
    family.simulate(theta.data(), path, model.data(), jac.data());
    Eigen::MatrixXd X(n, static_cast<Eigen::Index>(linear.size()));
    for (std::size_t i = 0; i < linear.size(); ++i) X.col(static_cast<Eigen::Index>(i)) = jac.col(linear[i]);
    if (!X.allFinite() || !model.allFinite()) continue;
    // F = model(θ with linear = 0) + X·c exactly, since F is linear in them.
    const Eigen::VectorXd c = X.colPivHouseholderQr().solve(f - model);
    double ssr = (model + X * c - f).squaredNorm();
    if (!std::isfinite(ssr)) continue;
    for (std::size_t i = 0; i < linear.size(); ++i) {
      const ParameterSpec& s = family.parameters()[static_cast<std::size_t>(linear[i])];
      theta[static_cast<std::size_t>(linear[i])] = std::clamp(c[static_cast<Eigen::Index>(i)], s.lower, s.upper);
    }
    scored.emplace_back(ssr, std::move(theta));
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < scored.size() && static_cast<int>(i) < keep; ++i)
    out.push_back(std::move(scored[i].second));
  return out;
}

}  // namespace mrid
