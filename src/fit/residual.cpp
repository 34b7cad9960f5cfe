#include "fit/residual.h"

#include <ceres/jet.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace mrid::fit_internal {

namespace {

template <typename T>
struct ShapeT {
  T gamma, beta, A, n;
};

template <typename T>
ShapeT<T> decode_shape_t(const ShapeCoding& c, const T* s) {
  const T two(2.0);
  if (c.gauge == ShapeGauge::kSaturation) {
    const T A = s[0], r = s[1];
    return {T(0.5) * A * (T(1.0) + r), T(0.5) * A * (T(1.0) - r), A, c.free_n ? s[2] : two};
  }
  return {s[0], s[1], s[2], c.free_n ? s[3] : two};
}

template <int K>
void z_with_jets(const FitData& d, const ShapeCoding& coding, const double* shape, int substeps,
                 Eigen::VectorXd& z, Eigen::MatrixXd& dz) {
  using J = ceres::Jet<double, K>;
  // Room for the largest coding (4): decode_shape_t's branches for the other
  // codings index past K, and GCC warns although they are never taken.
  J s[4] = {J(0.0), J(0.0), J(0.0), J(0.0)};
  for (int i = 0; i < K; ++i) s[i] = J(shape[i], i);
  const ShapeT<J> sh = decode_shape_t<J>(coding, s);
  const Eigen::Index n = d.x().size();
  z.resize(n);
  dz.resize(n, K);
  integrate_z_along_path_to<J>(d.x_path.data(), d.x_path.size(), substeps, sh.gamma, sh.beta,
                               sh.A, sh.n, !coding.free_n, J(0.0),
                               [&](Eigen::Index k, const J& zk) {
                                 if (k < d.prelude) return;
                                 z[k - d.prelude] = zk.a;
                                 for (int j = 0; j < K; ++j) dz(k - d.prelude, j) = zk.v[j];
                               });
}

}  // namespace

HysteresisShape decode_shape(const ShapeCoding& coding, const double* block) {
  const ShapeT<double> s = decode_shape_t<double>(coding, block);
  return {s.gamma, s.beta, s.A, s.n};
}

std::vector<double> encode_shape(const ShapeCoding& coding, const HysteresisShape& s) {
  std::vector<double> b;
  if (coding.gauge == ShapeGauge::kSaturation) {
    b = {s.A, (s.gamma - s.beta) / s.A};
  } else {
    b = {s.gamma, s.beta, s.A};
  }
  if (coding.free_n) b.push_back(s.n);
  return b;
}

BoucWenParams to_saturation_gauge(const BoucWenParams& p) {
  const double zs = z_saturation(shape_of(p));
  if (!(zs > 0.0) || !std::isfinite(zs)) return p;  // unbounded z: leave as given
  BoucWenParams q = p;
  const double s = 1.0 / zs;  // z' = s·z saturates at 1
  q.A = p.A * s;
  q.beta = p.beta / std::pow(s, p.n - 1.0);
  q.gamma = p.gamma / std::pow(s, p.n - 1.0);
  q.alpha = p.alpha / s;
  return q;
}

FitData make_fit_data(const ConditionedRun& run, bool thesis, int prelude_cycles) {
  FitData d;
  d.current_a = run.current_a;
  d.file = run.file;
  const Eigen::Index first = run.span.first, count = run.span.count;
  d.x_src = &run.x_mm;
  d.v_src = &run.v_mm_s;
  d.f_src = thesis ? &run.force_n : &run.force_raw_n;
  d.first = first;
  d.count = count;
  const auto period = static_cast<Eigen::Index>(
      std::lround(run.sample_rate_hz / run.stroke_frequency_hz));
  Eigen::VectorXd prelude;
  if (thesis) {
    prelude.resize(0);  // the seed starts z = 0 at the span's first sample
  } else if (first >= period) {
    const Eigen::Index len = std::min<Eigen::Index>(first, prelude_cycles * period);
    prelude = run.x_mm.segment(first - len, len);
  } else {
    // Not a cycle of record before the span: repeat the span's last whole
    // cycle, which ends where the span begins (the span holds whole cycles).
    const Eigen::Index len = std::min(period, count);
    prelude.resize(len * prelude_cycles);
    for (int c = 0; c < prelude_cycles; ++c)
      prelude.segment(c * len, len) = d.x().tail(len);
  }
  d.prelude = prelude.size();
  d.x_path.resize(d.prelude + count);
  d.x_path << prelude, d.x();
  d.dx_max = d.x_path.size() > 1
                 ? (d.x_path.tail(d.x_path.size() - 1) - d.x_path.head(d.x_path.size() - 1))
                       .cwiseAbs()
                       .maxCoeff()
                 : 0.0;
  return d;
}

void z_and_sensitivities(const FitData& d, const ShapeCoding& coding, const double* shape,
                         int substeps, Eigen::VectorXd& z, Eigen::MatrixXd& dz) {
  switch (coding.size()) {
    case 2: return z_with_jets<2>(d, coding, shape, substeps, z, dz);
    case 3: return z_with_jets<3>(d, coding, shape, substeps, z, dz);
    case 4: return z_with_jets<4>(d, coding, shape, substeps, z, dz);
  }
  throw Error("internal: unsupported shape block size");
}

Eigen::MatrixXd run_jacobian(const FitData& d, const ShapeCoding& coding, const double* shape,
                             const double* lin, int substeps, Eigen::VectorXd& residuals) {
  Eigen::VectorXd z;
  Eigen::MatrixXd dz;
  z_and_sensitivities(d, coding, shape, substeps, z, dz);
  const int ks = coding.size();
  Eigen::MatrixXd J(d.x().size(), ks + 4);
  J.leftCols(ks) = lin[2] * dz;
  J.col(ks) = d.v();
  J.col(ks + 1) = d.x();
  J.col(ks + 2) = z;
  J.col(ks + 3).setOnes();
  residuals = (lin[0] * d.v() + lin[1] * d.x() + lin[2] * z).array() + lin[3] - d.f().array();
  return J;
}

Trajectory::View Trajectory::at(const double* shape, bool with_jacobian) const {
  std::unique_lock<std::mutex> lock(mutex_);
  const int k = coding_.size();
  const bool same = key_.size() == static_cast<std::size_t>(k) &&
                    std::equal(key_.begin(), key_.end(), shape);
  if (!same || (with_jacobian && !has_jacobian_)) {
    if (with_jacobian) {
      z_and_sensitivities(data_, coding_, shape, substeps_, z_, dz_);
    } else {  // residual-only evaluations (Ceres's trial steps) need no sensitivities
      z_ = simulate_z(decode_shape(coding_, shape), data_.x_path, 0.0, substeps_)
               .segment(data_.prelude, data_.x().size());
    }
    key_.assign(shape, shape + k);
    has_jacobian_ = with_jacobian;
  }
  return {std::move(lock), z_, dz_};
}

namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// r = c0·v + k0·x + α·z + f0 − f over one chunk.
bool chunk_residuals(const FitData& d, const Eigen::VectorXd& z, Eigen::Index b, Eigen::Index n,
                     double c0, double k0, double alpha, double f0, double* residuals) {
  Eigen::Map<Eigen::VectorXd> r(residuals, n);
  r = (c0 * d.v().segment(b, n) + k0 * d.x().segment(b, n) + alpha * z.segment(b, n)).array() + f0 -
      d.f().segment(b, n).array();
  return r.allFinite();
}

}  // namespace

RunCost::RunCost(const Trajectory& trajectory, Eigen::Index begin, Eigen::Index count)
    : trajectory_(trajectory), begin_(begin), count_(count) {
  set_num_residuals(static_cast<int>(count));
  mutable_parameter_block_sizes()->push_back(trajectory.coding().size());
  mutable_parameter_block_sizes()->push_back(4);
}

bool RunCost::Evaluate(double const* const* p, double* residuals, double** jacobians) const {
  const auto view = trajectory_.at(p[0], jacobians && jacobians[0]);
  const FitData& d = trajectory_.data();
  const double c0 = p[1][0], k0 = p[1][1], alpha = p[1][2], f0 = p[1][3];
  const Eigen::Index b = begin_, n = count_;
  if (!chunk_residuals(d, view.z, b, n, c0, k0, alpha, f0, residuals)) return false;
  if (!jacobians) return true;
  if (jacobians[0])
    Eigen::Map<RowMat>(jacobians[0], n, trajectory_.coding().size()) =
        alpha * view.dz.middleRows(b, n);
  if (jacobians[1]) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>> J(jacobians[1], n, 4);
    J.col(0) = d.v().segment(b, n);
    J.col(1) = d.x().segment(b, n);
    J.col(2) = view.z.segment(b, n);
    J.col(3).setOnes();
  }
  return true;
}

JointRunCost::JointRunCost(const Trajectory& trajectory, Eigen::Index begin, Eigen::Index count,
                           int degree)
    : trajectory_(trajectory), begin_(begin), count_(count), degree_(degree) {
  set_num_residuals(static_cast<int>(count));
  const int m = degree + 1;
  *mutable_parameter_block_sizes() = {trajectory.coding().size() - 1, m, m, 1, m, m};
}

bool JointRunCost::Evaluate(double const* const* p, double* residuals, double** jacobians) const {
  const FitData& d = trajectory_.data();
  const int m = degree_ + 1, ks = trajectory_.coding().size();
  Eigen::VectorXd powers(m);
  for (int j = 0; j < m; ++j) powers[j] = std::pow(d.current_a, j);
  using Vec = Eigen::Map<const Eigen::VectorXd>;
  const double A = std::exp(Vec(p[1], m).dot(powers));
  double shape[3] = {A, p[0][0], ks > 2 ? p[0][1] : 0.0};  // [A, r(, n)] of this run's current
  const bool need_dz = jacobians && (jacobians[0] || jacobians[1]);
  const auto view = trajectory_.at(shape, need_dz);
  const double c0 = Vec(p[2], m).dot(powers), f0 = p[3][0];
  const double alpha = Vec(p[4], m).dot(powers), k0 = Vec(p[5], m).dot(powers);
  const Eigen::Index b = begin_, n = count_;
  if (!chunk_residuals(d, view.z, b, n, c0, k0, alpha, f0, residuals)) return false;
  if (!jacobians) return true;
  if (jacobians[0])
    Eigen::Map<RowMat>(jacobians[0], n, ks - 1) = alpha * view.dz.middleRows(b, n).rightCols(ks - 1);
  if (jacobians[1])  // ∂A/∂(ln A coefficient j) = A·I^j
    Eigen::Map<RowMat>(jacobians[1], n, m) = (alpha * A) * view.dz.col(0).segment(b, n) * powers.transpose();
  if (jacobians[2]) Eigen::Map<RowMat>(jacobians[2], n, m) = d.v().segment(b, n) * powers.transpose();
  if (jacobians[3]) Eigen::Map<Eigen::VectorXd>(jacobians[3], n).setOnes();
  if (jacobians[4]) Eigen::Map<RowMat>(jacobians[4], n, m) = view.z.segment(b, n) * powers.transpose();
  if (jacobians[5]) Eigen::Map<RowMat>(jacobians[5], n, m) = d.x().segment(b, n) * powers.transpose();
  return true;
}

namespace {

// Σ_{|l|≤L} (1 − |l|/(L+1)) Σ_k g_k g_{k−l}ᵀ, the Bartlett-weighted sum of the
// scores' autocovariances, as SᵀS / (L+1) with S_t = Σ_{j=t−L..t} g_j over
// t = 0 … n+L−1 (g zero outside the record): rows i and j share L+1−|i−j|
// of those windows, which is their Bartlett weight. One n × p product
// instead of one per lag (21 lags at 20 000 samples, 30 at 200 000). The
// window sums slide (add the new row, drop the old) and restart from their
// definition every kRestart rows, so rounding cannot accumulate over the
// record; S is formed kRestart rows at a time.
Eigen::MatrixXd bartlett_meat(const Eigen::MatrixXd& g, int lags) {
  constexpr Eigen::Index kRestart = 2048;
  const Eigen::Index n = g.rows(), p = g.cols(), L = lags, total = n + L;
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(p, p);
  Eigen::MatrixXd block(std::min(kRestart, total), p);
  Eigen::RowVectorXd sum(p);
  for (Eigen::Index t0 = 0; t0 < total; t0 += kRestart) {
    const Eigen::Index rows = std::min(kRestart, total - t0);
    const Eigen::Index lo = std::max<Eigen::Index>(0, t0 - L), hi = std::min(t0, n - 1);
    sum = hi >= lo ? Eigen::RowVectorXd(g.middleRows(lo, hi - lo + 1).colwise().sum())
                   : Eigen::RowVectorXd::Zero(p);
    block.row(0) = sum;
    for (Eigen::Index t = t0 + 1; t < t0 + rows; ++t) {
      if (t < n) sum += g.row(t);
      if (t - L - 1 >= 0) sum -= g.row(t - L - 1);
      block.row(t - t0) = sum;
    }
    meat.noalias() += block.topRows(rows).transpose() * block.topRows(rows);
  }
  return meat / static_cast<double>(L + 1);
}

}  // namespace

Eigen::MatrixXd hac_covariance(const Eigen::MatrixXd& bread, Eigen::MatrixXd J,
                               const Eigen::VectorXd& r, int min_lags) {
  const Eigen::Index n = J.rows();
  Eigen::MatrixXd& g = J;  // n × p scores g_k = r_k J_k
  g.array().colwise() *= r.array();
  // Newey–West automatic bandwidth 4 (n/100)^(2/9), widened to cover a
  // 2nd-order low-pass's correlation length.
  const int lags = std::max(min_lags, static_cast<int>(std::ceil(4.0 * std::pow(n / 100.0, 2.0 / 9.0))) + 8);
  const Eigen::MatrixXd meat = bartlett_meat(g, lags);
  const double dof = static_cast<double>(n) / std::max<double>(1.0, n - J.cols());
  return dof * bread * meat * bread;
}

// (JᵀJ)⁻¹ — the covariance Ceres's Covariance (DENSE_SVD, pseudo-inverse)
// computes — formed here from the Jacobian already in hand: Ceres's version
// copies the n × p Jacobian several times (60 MB at 200 000 samples).
// Columns are equilibrated first so the rank cut-off is scale free; the
// thesis mode's seven free parameters have an exact null direction (the
// gauge), which the pseudo-inverse drops.
Eigen::MatrixXd normal_pseudo_inverse(const Eigen::MatrixXd& J) {
  const Eigen::VectorXd scale = J.colwise().norm().cwiseMax(1e-300).cwiseInverse().transpose();
  const Eigen::MatrixXd N = scale.asDiagonal() * (J.transpose() * J) * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(N);
  const Eigen::VectorXd ev = es.eigenvalues();
  const double cutoff = 1e-12 * ev.cwiseAbs().maxCoeff();
  const Eigen::VectorXd inv = ev.unaryExpr([&](double e) { return e > cutoff ? 1.0 / e : 0.0; });
  return scale.asDiagonal() * (es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose()) *
         scale.asDiagonal();
}

}  // namespace mrid::fit_internal
