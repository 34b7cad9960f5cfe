// hac_covariance and normal_pseudo_inverse against independent references:
// the Newey–West lag sum written out lag by lag, and closed forms.
// Ceres first (fit/residual.h): glog's CHECK must give way to Catch's.
#include "fit/residual.h"
#undef CHECK

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <random>

using namespace mrid::fit_internal;

namespace {

// The textbook form: meat = Γ0 + Σ_{l=1..L} (1 − l/(L+1)) (Γl + Γlᵀ).
Eigen::MatrixXd lag_by_lag_hac(const Eigen::MatrixXd& bread, const Eigen::MatrixXd& J,
                               const Eigen::VectorXd& r) {
  const Eigen::Index n = J.rows(), p = J.cols();
  const Eigen::MatrixXd g = J.array().colwise() * r.array();
  const int lags = static_cast<int>(std::ceil(4.0 * std::pow(n / 100.0, 2.0 / 9.0))) + 8;
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(p, p);
  for (Eigen::Index i = 0; i < n; ++i) meat += g.row(i).transpose() * g.row(i);
  for (int l = 1; l <= lags && l < n; ++l) {
    const double w = 1.0 - static_cast<double>(l) / (lags + 1);
    Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(p, p);
    for (Eigen::Index k = l; k < n; ++k) gamma += g.row(k).transpose() * g.row(k - l);
    meat += w * (gamma + gamma.transpose());
  }
  const double dof = static_cast<double>(n) / std::max<double>(1.0, n - p);
  return dof * bread * meat * bread;
}

// Scores with the autocorrelation of low-passed noise, as in a fit's residuals.
void correlated_problem(Eigen::Index n, int p, unsigned seed, Eigen::MatrixXd& J, Eigen::VectorXd& r) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  J.resize(n, p);
  r.resize(n);
  double smooth = 0.0;
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int j = 0; j < p; ++j) J(k, j) = std::sin(0.01 * (j + 1) * k) + 0.3 * normal(rng);
    smooth = 0.9 * smooth + normal(rng);
    r[k] = smooth;
  }
}

}  // namespace

TEST_CASE("HAC covariance by moving sums equals the lag-by-lag Newey-West sum") {
  // Record lengths on both sides of the 2048-row restart of the window sums,
  // and shorter than the lag window itself.
  for (const Eigen::Index n : {5, 40, 2047, 2048, 2049, 9000}) {
    Eigen::MatrixXd J;
    Eigen::VectorXd r;
    correlated_problem(n, 4, static_cast<unsigned>(n), J, r);
    const Eigen::MatrixXd bread = normal_pseudo_inverse(J);
    const Eigen::MatrixXd fast = hac_covariance(bread, J, r);
    const Eigen::MatrixXd ref = lag_by_lag_hac(bread, J, r);
    INFO("n = " << n);
    // Both are sums of the same ~n·L products in another order: agreement
    // to 1e-10 of the largest entry is round-off, not approximation.
    CHECK((fast - ref).cwiseAbs().maxCoeff() <= 1e-10 * ref.cwiseAbs().maxCoeff());
  }
}

TEST_CASE("HAC covariance of constant scores has the Bartlett closed form") {
  // J = 1 (one column), r = 1: every g_k = 1, so the meat is
  // n + 2 Σ_{l=1..L} (1 − l/(L+1)) (n − l) and bread = 1/n.
  const Eigen::Index n = 1000;
  const Eigen::MatrixXd J = Eigen::MatrixXd::Ones(n, 1);
  const Eigen::VectorXd r = Eigen::VectorXd::Ones(n);
  const int L = static_cast<int>(std::ceil(4.0 * std::pow(n / 100.0, 2.0 / 9.0))) + 8;
  double meat = n;
  for (int l = 1; l <= L; ++l) meat += 2.0 * (1.0 - l / (L + 1.0)) * (n - l);
  const double expected = (static_cast<double>(n) / (n - 1)) * meat / (double(n) * n);
  const Eigen::MatrixXd bread = normal_pseudo_inverse(J);
  CHECK(bread(0, 0) == Approx(1.0 / n).epsilon(1e-12));
  CHECK(hac_covariance(bread, J, r)(0, 0) == Approx(expected).epsilon(1e-12));
}
