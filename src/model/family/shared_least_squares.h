// Least squares with columns shared by many problems, for start-value
// searches that try one model shape after another against the same data.
#pragma once
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <utility>

namespace mrid {

// Least squares F ≈ Z·a + B·b for many Z against the same B and F, by the
// normal equations: B's Gram blocks are formed once, each Z adds only its
// own. (A QR of the whole matrix per trial made Spencer's start search for
// a varying current a quarter of a white-noise fit: 780 trials on 9 000
// samples.) The columns are scaled to unit norm before the small system is
// solved, so its condition κ is that of their correlations, not of their
// units; the normal equations square it. The coefficients are start values
// and the residual sum of squares ranks them, which ~κ²·1e-16 of relative
// error leaves alone. Where the scaled system is rank deficient (a column
// that is zero or a combination of others) the trial falls back to a QR of
// the whole matrix, whose pivoting picks its basic solution, and where the
// residual is so small next to |F|² that taking it as |F|² − 2cᵀg + cᵀGc
// would cancel, it is summed directly.
class SharedColumnsLeastSquares {
 public:
  SharedColumnsLeastSquares(Eigen::MatrixXd B, Eigen::VectorXd F)
      : B_(std::move(B)), F_(std::move(F)), BtB_(B_.transpose() * B_), BtF_(B_.transpose() * F_),
        FtF_(F_.squaredNorm()) {}

  // The coefficients (a, b) of the best fit with columns Z, and its residual
  // sum of squares.
  double solve(const Eigen::MatrixXd& Z, Eigen::VectorXd& c) const {
    const Eigen::Index p = Z.cols(), q = B_.cols();
    Eigen::MatrixXd G(p + q, p + q);
    G.topLeftCorner(p, p).noalias() = Z.transpose() * Z;
    G.topRightCorner(p, q).noalias() = Z.transpose() * B_;
    G.bottomLeftCorner(q, p) = G.topRightCorner(p, q).transpose();
    G.bottomRightCorner(q, q) = BtB_;
    Eigen::VectorXd g(p + q);
    g.head(p).noalias() = Z.transpose() * F_;
    g.tail(q) = BtF_;
    const Eigen::VectorXd scale =
        G.diagonal().unaryExpr([](double d) { return d > 0 ? 1.0 / std::sqrt(d) : 1.0; });
    const auto S = scale.asDiagonal();
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(S * G * S);
    if (qr.rank() < p + q) return solve_whole(Z, c);
    c = S * qr.solve(S * g);
    const double ssr = FtF_ - 2.0 * c.dot(g) + c.dot(G * c);
    return ssr > 1e-8 * FtF_ ? ssr : residual(Z, c);
  }

 private:
  double solve_whole(const Eigen::MatrixXd& Z, Eigen::VectorXd& c) const {
    Eigen::MatrixXd X(Z.rows(), Z.cols() + B_.cols());
    X << Z, B_;
    c = X.colPivHouseholderQr().solve(F_);
    return (X * c - F_).squaredNorm();
  }
  double residual(const Eigen::MatrixXd& Z, const Eigen::VectorXd& c) const {
    return (F_ - Z * c.head(Z.cols()) - B_ * c.tail(B_.cols())).squaredNorm();
  }

  Eigen::MatrixXd B_;
  Eigen::VectorXd F_;
  Eigen::MatrixXd BtB_;
  Eigen::VectorXd BtF_;
  double FtF_;
};

}  // namespace mrid
